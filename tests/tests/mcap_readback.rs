//! The log of a closed-loop run, read back through the `mcap` crate and `serde_json::Value` — not
//! through wairlog's own structs: schemas, channels, message counts, one decoded message per topic.
use std::collections::BTreeMap;
use wair::{RunHooks, Scenario};

#[test]
fn closed_loop_log_reads_back_independently() {
    let dir = std::env::temp_dir().join(format!("wair-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut s = Scenario { slope_deg: 30.0, duration_s: 0.6, ..Default::default() };
    s.output.mcap = Some(dir.join("run.mcap"));
    s.output.summary = Some(dir.join("run.summary.json"));
    let out = wair::run(&s, &RunHooks::default()).unwrap();
    let path = out.log.expect("a log");
    assert!(!dir.join("run.mcap.partial").exists(), "the partial file was not renamed");
    let bytes = std::fs::read(&path).unwrap();

    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary section");
    let stats = summary.stats.as_ref().expect("statistics");
    let mut topics = BTreeMap::new();
    for (id, ch) in &summary.channels {
        let schema = ch.schema.as_ref().expect("schema");
        assert_eq!(ch.message_encoding, "json");
        assert_eq!(schema.encoding, "jsonschema");
        topics.insert(ch.topic.clone(), (*id, schema.name.clone()));
    }
    let expect = [
        ("/tf", "foxglove.FrameTransforms"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/grf", "wair.Grf"),
        ("/cone_use", "wair.ConeUse"),
        ("/thrust", "wair.Thrust"),
        ("/joints", "wair.Joints"),
        ("/body", "wair.Body"),
        ("/mpc", "wair.Mpc"),
    ];
    for (topic, schema) in expect {
        let (_, name) = topics.get(topic).unwrap_or_else(|| panic!("no channel {topic}"));
        assert_eq!(name, schema, "{topic}");
    }

    // Count and decode every message independently.
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut first: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        *counts.entry(topic.clone()).or_default() += 1;
        first.entry(topic).or_insert_with(|| serde_json::from_slice(&m.data).expect("JSON message"));
    }
    for (topic, (id, _)) in &topics {
        let n = counts.get(topic).copied().unwrap_or(0);
        assert_eq!(stats.channel_message_counts.get(id).copied().unwrap_or(0), n, "{topic}");
    }
    // 0.6 s of series at 250 Hz, scene at 25 Hz. MPC: the initialisation solve plus the ticks at
    // 0.02 … 0.58 s, each logged when its plan is collected one period later — the solve started
    // at 0.58 s is still in flight when the run ends at 0.6 s and is dropped: 1 + 28.
    assert_eq!(counts["/grf"], 150);
    assert_eq!(counts["/scene"], 15);
    assert_eq!(counts["/mpc"], 29);
    let grf = &first["/grf"];
    assert_eq!(grf["feet"].as_array().unwrap().len(), 4);
    assert!(grf["feet"][0]["normal"].is_number());
    let joints = &first["/joints"];
    assert_eq!(joints["torque"].as_array().unwrap().len(), 12);
    assert!(first["/thrust"]["norm"].as_f64().unwrap() >= 0.0);
    assert!(first["/body"]["position"][2].as_f64().unwrap() > 0.1);
    assert!(first["/mpc"]["solve_ms"].as_f64().unwrap() > 0.0);
    assert!(first["/scene"]["entities"].as_array().unwrap().len() >= 3);
    assert!(first["/tf"]["transforms"].as_array().unwrap().len() >= 14);
    assert!(first["/cone_use"]["feet"].is_array());

    // The run's end status is in the metadata.
    let mut found = false;
    for rec in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Metadata(md) = rec.unwrap() {
            if md.name == "wair.run" {
                assert_eq!(md.metadata.get("status").map(String::as_str), Some("completed"));
                found = true;
            }
        }
    }
    assert!(found, "no wair.run metadata");
}
