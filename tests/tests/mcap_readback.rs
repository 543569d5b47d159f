//! The log of a closed-loop run, read back through the `mcap` crate, `serde_json::Value` and
//! `prost` with the SDK's message types — not through wairlog's reader: schemas, channels,
//! message counts, one decoded message per topic; then two runs of the same scenario compared
//! message by message.
use std::collections::BTreeMap;

use foxglove::messages::{FrameTransforms, SceneUpdate};
use prost::Message as _;
use wair::{RunHooks, Scenario};

fn run(dir: &std::path::Path, duration_s: f64) -> Vec<u8> {
    std::fs::create_dir_all(dir).unwrap();
    let mut s = Scenario { slope_deg: 30.0, duration_s, ..Default::default() };
    s.output.mcap = Some(dir.join("run.mcap"));
    s.output.summary = Some(dir.join("run.summary.json"));
    let out = wair::run(&s, &RunHooks::default()).unwrap();
    let path = out.log.expect("a log");
    assert!(!dir.join("run.mcap.partial").exists(), "the partial file was not renamed");
    std::fs::read(&path).unwrap()
}

#[test]
fn closed_loop_log_reads_back_independently() {
    let dir = std::env::temp_dir().join(format!("wair-mcap-{}", std::process::id()));
    let bytes = run(&dir, 0.6);

    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary section");
    let stats = summary.stats.as_ref().expect("statistics");
    let mut topics = BTreeMap::new();
    for (id, ch) in &summary.channels {
        let schema = ch.schema.as_ref().expect("schema");
        topics.insert(ch.topic.clone(), (*id, schema.name.clone(), ch.message_encoding.clone()));
    }
    let expect = [
        ("/tf", "foxglove.FrameTransforms", "protobuf"),
        ("/scene", "foxglove.SceneUpdate", "protobuf"),
        ("/terrain", "foxglove.SceneUpdate", "protobuf"),
        ("/grf", "wair.Grf", "json"),
        ("/cone_use", "wair.ConeUse", "json"),
        ("/thrust", "wair.Thrust", "json"),
        ("/joints", "wair.Joints", "json"),
        ("/body", "wair.Body", "json"),
        ("/mpc", "wair.Mpc", "json"),
        ("/plan", "wair.Plan", "json"),
    ];
    for (topic, schema, encoding) in expect {
        let (_, name, enc) = topics.get(topic).unwrap_or_else(|| panic!("no channel {topic}"));
        assert_eq!((name.as_str(), enc.as_str()), (schema, encoding), "{topic}");
    }

    // Count and decode every message independently.
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut first: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    let mut thrust: Vec<serde_json::Value> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        *counts.entry(topic.clone()).or_default() += 1;
        if m.channel.message_encoding == "json" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON message");
            if topic == "/thrust" {
                thrust.push(v);
            }
        } else if topic == "/tf" {
            FrameTransforms::decode(&m.data[..]).expect("protobuf FrameTransforms");
        } else {
            SceneUpdate::decode(&m.data[..]).expect("protobuf SceneUpdate");
        }
        first.entry(topic).or_insert_with(|| m.data.to_vec());
    }
    for (topic, (id, _, _)) in &topics {
        let n = counts.get(topic).copied().unwrap_or(0);
        assert_eq!(stats.channel_message_counts.get(id).copied().unwrap_or(0), n, "{topic}");
    }
    // 0.6 s of series at 250 Hz, scene at 25 Hz, the static scene once. MPC and plan: the
    // initialisation solve plus the ticks at 0.02 … 0.58 s, each logged when its plan is collected
    // one period later — the solve started at 0.58 s is still in flight when the run ends at
    // 0.6 s and is dropped: 1 + 28.
    assert_eq!(counts["/grf"], 150);
    assert_eq!(counts["/scene"], 15);
    assert_eq!(counts["/terrain"], 1);
    assert_eq!(counts["/mpc"], 29);
    assert_eq!(counts["/plan"], 29);
    let json = |t: &str| -> serde_json::Value { serde_json::from_slice(&first[t]).unwrap() };
    let grf = json("/grf");
    assert_eq!(grf["feet"].as_array().unwrap().len(), 4);
    assert!(grf["feet"][0]["normal"].is_number());
    assert_eq!(json("/joints")["torque"].as_array().unwrap().len(), 12);
    // /thrust, every message: the applied thrust (S frame), its norm and its share of the weight
    // m g = 6.32 kg × 9.81 m/s², within the plant's 78.48 N limit; at 30° it pushes up the slope
    // (+x of S, against m g sin θ) from the first message on (measured 2.3–3.9 N along x, norm
    // 2.3–4.7 N).
    assert_eq!(thrust.len(), 150);
    let weight = hrom::Params::husky().mass * 9.81;
    for v in &thrust {
        let f: Vec<f64> = v["force"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).collect();
        let (norm, share) = (v["norm"].as_f64().unwrap(), v["share_of_weight"].as_f64().unwrap());
        let len = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!((norm - len).abs() <= 1e-12 * len, "{v}");
        assert!((share - norm / weight).abs() <= 1e-12 * share, "{v}");
        assert!(norm <= 78.48 + 1e-9, "{v}");
        assert!(f[0] > 0.0, "thrust not up the slope: {v}");
    }
    assert!(json("/body")["position"][2].as_f64().unwrap() > 0.1);
    assert!(json("/mpc")["solve_ms"].as_f64().unwrap() > 0.0);
    assert!(json("/cone_use")["feet"].is_array());
    let plan = json("/plan");
    assert!(plan["points"].as_array().unwrap().len() >= 5, "{plan}");
    assert!(plan["points"][0]["z"].as_f64().unwrap() > 0.1, "COM height of the first knot");
    assert_eq!(plan["thrust"].as_array().unwrap().len(), plan["points"].as_array().unwrap().len());
    let scene = SceneUpdate::decode(&first["/scene"][..]).unwrap();
    assert_eq!(scene.entities.iter().filter(|e| e.id.starts_with("link/")).count(), 13);
    let tf = FrameTransforms::decode(&first["/tf"][..]).unwrap();
    assert_eq!(tf.transforms.len(), 2);
    let terrain = SceneUpdate::decode(&first["/terrain"][..]).unwrap();
    assert_eq!(terrain.entities[0].id, "slope");

    // The run's end status is in the metadata.
    let mut found = false;
    for rec in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Metadata(md) = rec.unwrap() {
            if md.name == "wair.run" {
                assert_eq!(md.metadata.get("status").map(String::as_str), Some("completed"));
                assert_eq!(md.metadata.get("format").map(String::as_str), Some("wair-log/2"));
                found = true;
            }
        }
    }
    assert!(found, "no wair.run metadata");
    // And `report`'s reader gets the series and the scene from it.
    let log = wairlog::read_with(dir.join("run.mcap"), wairlog::ReadOptions { scene: true }).unwrap();
    assert_eq!(log.grf.map(|s| s.len()), Some(150));
    assert_eq!(log.scene.map(|s| s.len()), Some(15));
    assert!((log.slope_rad.unwrap() - 30f64.to_radians()).abs() < 1e-12);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two closed-loop runs of the same scenario: every message identical — channels, log times,
/// payload bytes — except the one wall-clock quantity a log holds, the MPC solve time
/// (`/mpc.solve_ms`, a measurement of this machine). Byte-identical files for identical
/// messages are `two_runs_that_log_the_same_messages_give_identical_bytes` in wairlog.
#[test]
fn two_closed_loop_runs_log_the_same_messages() {
    let base = std::env::temp_dir().join(format!("wair-mcap-det-{}", std::process::id()));
    let messages = |bytes: &[u8]| -> Vec<(String, u64, Vec<u8>)> {
        mcap::MessageStream::new(bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                let mut data = m.data.to_vec();
                if m.channel.topic == "/mpc" {
                    let mut v: serde_json::Value = serde_json::from_slice(&data).unwrap();
                    v["solve_ms"] = serde_json::Value::Null;
                    data = serde_json::to_vec(&v).unwrap();
                }
                (m.channel.topic.clone(), m.log_time, data)
            })
            .collect()
    };
    let a = messages(&run(&base.join("a"), 0.3));
    let b = messages(&run(&base.join("b"), 0.3));
    assert!(a.len() > 300, "{} messages", a.len());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(x == y, "{} at {} ns differs between two runs", x.0, x.1);
    }
    let _ = std::fs::remove_dir_all(&base);
}
