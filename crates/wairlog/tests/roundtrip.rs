//! The log read back through an independent path: the `mcap` crate's own reader
//! (`Summary::read`, `MessageStream`, `LinearReader`) and `serde_json::Value` — not wairlog's
//! structs — checks schemas, channels, message counts and one decoded message per topic. Then the
//! file policy (partial name, drop, end status) and wairlog's reader errors.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::Record;
use serde_json::Value;
use wairlog::{
    ns_from_secs, BodySample, ConeSample, GrfSample, JointSample, LinkShape, LinkVisual, LogWriter,
    MpcSample, PlanSample, Pose, RunEnd, SceneFrame, ThrustSample,
};

const SLOPE_DEG: f64 = 45.0;
/// 0.2 s at 1 kHz series, 100 Hz scene, 50 Hz MPC and plan.
const STEPS: u64 = 200;

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wairlog-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn frame(t: f64) -> SceneFrame {
    let body = Pose { position: [0.15 * t, 0.0, 0.2585], orientation: [0.0, 0.0, 0.0, 1.0] };
    let mut links = vec![LinkVisual {
        name: "torso".into(),
        shape: LinkShape::Box,
        pose: body,
        size: [0.4, 0.09, 0.08],
        color: [0.2, 0.2, 0.25, 1.0],
    }];
    for (i, leg) in wairlog::LEG_NAMES.iter().enumerate() {
        let x = if i < 2 { 0.18 } else { -0.22 };
        let y = if i % 2 == 0 { -0.045 } else { 0.045 };
        links.push(LinkVisual {
            name: format!("{leg}_thigh"),
            shape: LinkShape::Cylinder,
            pose: Pose { position: [body.position[0] + x, y, 0.16], orientation: [0.0, 0.0, 0.0, 1.0] },
            size: [0.02, 0.02, 0.2],
            color: [0.8, 0.3, 0.1, 1.0],
        });
    }
    SceneFrame {
        slope_rad: SLOPE_DEG.to_radians(),
        body,
        links,
        feet: [[0.18, -0.045, 0.0], [0.18, 0.045, 0.0], [-0.22, -0.045, 0.0], [-0.22, 0.045, 0.0]],
        contact: [true, false, false, true],
        grf: [[-5.0, 0.0, 20.0], [0.0; 3], [0.0; 3], [-4.0, 1.0, 18.0]],
        cone_use: [Some(0.3), None, None, Some(0.9)],
        thrust: [-20.0, 0.0, 5.0],
        planned_path: (0..10).map(|k| [0.15 * (t + 0.05 * k as f64), 0.0, 0.2585]).collect(),
    }
}

/// Writes every topic; returns the expected per-topic counts.
fn write_all(w: &mut LogWriter) -> BTreeMap<&'static str, u64> {
    for k in 0..STEPS {
        let t = k as f64 * 1e-3;
        let ns = ns_from_secs(t);
        let c = k % 250 < 125;
        w.write_grf(ns, &GrfSample::new([c, !c, !c, c], [[1.0, 2.0, 30.0]; 4], [[0.1 * t, 0.0, 0.0]; 4]))
            .unwrap();
        w.write_cone_use(ns, &ConeSample::new(1.0, [c, !c, !c, c], [Some(0.4), None, None, Some(0.5)]))
            .unwrap();
        w.write_thrust(ns, &ThrustSample::new([-30.0, 0.0, 10.0], 62.0)).unwrap();
        let q = [0.1 * k as f64; 12];
        w.write_joints(ns, &JointSample::new(q, [0.5; 12], [1.5; 12])).unwrap();
        w.write_body(
            ns,
            &BodySample {
                position: [0.15 * t, 0.0, 0.2585],
                rpy: [0.0; 3],
                velocity: [0.15, 0.0, 0.0],
                omega: [0.0; 3],
                speed_along_slope: 0.15,
            },
        )
        .unwrap();
        if k % 10 == 0 {
            w.write_scene(ns, &frame(t)).unwrap();
        }
        if k % 20 == 0 {
            w.write_mpc(
                ns,
                &MpcSample { solve_ms: 3.5, status: "Converged".into(), scp_iterations: 4, max_defect: 1e-7 },
            )
            .unwrap();
            w.write_plan(
                ns,
                &PlanSample {
                    t0: t,
                    dt: vec![0.0, 0.05],
                    points: vec![[0.0, 0.0, 0.2585], [0.0075, 0.0, 0.2585]],
                },
            )
            .unwrap();
        }
    }
    BTreeMap::from([
        ("/grf", STEPS),
        ("/cone_use", STEPS),
        ("/thrust", STEPS),
        ("/joints", STEPS),
        ("/body", STEPS),
        ("/tf", STEPS / 10),
        ("/scene", STEPS / 10),
        ("/mpc", STEPS / 20),
        ("/plan", STEPS / 20),
    ])
}

fn write_log(dir: &Path, end: RunEnd) -> (PathBuf, BTreeMap<&'static str, u64>) {
    let path = dir.join("wair-45deg.mcap");
    let mut w = LogWriter::create(&path).unwrap();
    w.set_config(r#"{"slope_deg":45.0,"seed":7}"#);
    let counts = write_all(&mut w);
    assert!(!path.exists(), "the final name must not exist before finish");
    assert!(w.partial_path().exists());
    assert_eq!(w.finish(end).unwrap(), path);
    (path, counts)
}

/// A small jsonschema check (the subset the schemas use: object/required/properties, array/items,
/// number, integer, string, boolean, oneOf of consts). Returns the first mismatch.
fn check(schema: &Value, v: &Value, at: &str) -> Result<(), String> {
    if let Some(alts) = schema.get("oneOf").and_then(Value::as_array) {
        return alts
            .iter()
            .any(|a| a.get("const") == Some(v))
            .then_some(())
            .ok_or(format!("{at}: {v} matches no oneOf const"));
    }
    let ty = schema["type"].as_str().ok_or(format!("{at}: schema without type"))?;
    let ok = match ty {
        "object" => {
            let o = v.as_object().ok_or(format!("{at}: not an object"))?;
            for r in schema["required"].as_array().into_iter().flatten() {
                let k = r.as_str().unwrap_or_default();
                if !o.contains_key(k) {
                    return Err(format!("{at}: missing required {k}"));
                }
            }
            for (k, sub) in schema["properties"].as_object().into_iter().flatten() {
                if let Some(x) = o.get(k) {
                    check(sub, x, &format!("{at}.{k}"))?;
                }
            }
            true
        }
        "array" => {
            let a = v.as_array().ok_or(format!("{at}: not an array"))?;
            for (i, x) in a.iter().enumerate() {
                check(&schema["items"], x, &format!("{at}[{i}]"))?;
            }
            true
        }
        "number" => v.is_number(),
        "integer" => v.is_u64() || v.is_i64(),
        "string" => v.is_string(),
        "boolean" => v.is_boolean(),
        other => return Err(format!("{at}: unsupported schema type {other}")),
    };
    ok.then_some(()).ok_or(format!("{at}: {v} is not {ty}"))
}

/// `wair.run` via the mcap crate's linear reader.
fn run_record(buf: &[u8]) -> BTreeMap<String, String> {
    let mut found = None;
    for rec in mcap::read::LinearReader::new(buf).unwrap() {
        if let Record::Metadata(m) = rec.unwrap() {
            if m.name == "wair.run" {
                found = Some(m.metadata);
            }
        }
    }
    found.expect("wair.run metadata record")
}

#[test]
fn log_reads_back_through_the_mcap_crate() {
    let dir = tmpdir("roundtrip");
    let (path, expected) = write_log(&dir, RunEnd::Completed);
    assert!(!wairlog::writer::partial_path(&path).exists());
    let buf = std::fs::read(&path).unwrap();

    // Summary: schemas, channels, statistics.
    let summary = mcap::Summary::read(&buf).unwrap().expect("summary present");
    let topics: BTreeMap<String, (String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (c.topic.clone(), (c.message_encoding.clone(), s.name.clone(), s.encoding.clone()))
        })
        .collect();
    let want_schema = [
        ("/tf", "foxglove.FrameTransforms"),
        ("/scene", "foxglove.SceneUpdate"),
        ("/grf", "wair.Grf"),
        ("/cone_use", "wair.ConeUse"),
        ("/thrust", "wair.Thrust"),
        ("/joints", "wair.Joints"),
        ("/body", "wair.Body"),
        ("/mpc", "wair.Mpc"),
        ("/plan", "wair.Plan"),
    ];
    assert_eq!(topics.len(), want_schema.len());
    for (topic, schema) in want_schema {
        let (menc, sname, senc) = &topics[topic];
        assert_eq!((menc.as_str(), sname.as_str(), senc.as_str()), ("json", schema, "jsonschema"));
    }
    for s in summary.schemas.values() {
        let v: Value = serde_json::from_slice(&s.data).unwrap();
        assert_eq!(v["title"], Value::from(s.name.clone()), "schema text titled by its name");
    }
    let stats = summary.stats.as_ref().expect("statistics");
    let total: u64 = expected.values().sum();
    assert_eq!(stats.message_count, total);
    assert_eq!(stats.channel_count, 9);
    assert_eq!(stats.metadata_count, 1);
    for (id, n) in &stats.channel_message_counts {
        assert_eq!(
            *n,
            expected[summary.channels[id].topic.as_str()],
            "stats of {}",
            summary.channels[id].topic
        );
    }
    assert_eq!(stats.message_end_time, ns_from_secs((STEPS - 1) as f64 * 1e-3));

    // Stream: count messages and decode the first of each topic as untyped JSON.
    let mut counted: BTreeMap<String, u64> = BTreeMap::new();
    let mut first: BTreeMap<String, (u64, Value)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        *counted.entry(m.channel.topic.clone()).or_default() += 1;
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        first.entry(m.channel.topic.clone()).or_insert((m.log_time, v));
    }
    for (topic, n) in &expected {
        assert_eq!(counted[*topic], *n, "{topic}");
    }
    // Each topic's first message conforms to the schema registered for its channel.
    for c in summary.channels.values() {
        let schema: Value = serde_json::from_slice(&c.schema.as_ref().unwrap().data).unwrap();
        check(&schema, &first[&c.topic].1, &c.topic).unwrap();
    }
    let v = |t: &str| &first[t].1;
    // /tf: world → slope is a rotation about y by −θ.
    let tf = &v("/tf")["transforms"];
    assert_eq!(tf[0]["parent_frame_id"], "world");
    assert_eq!(tf[0]["child_frame_id"], "slope");
    let qy = tf[0]["rotation"]["y"].as_f64().unwrap();
    assert!((qy - (-SLOPE_DEG.to_radians() / 2.0).sin()).abs() < 1e-12);
    assert_eq!(tf[1]["child_frame_id"], "body");
    assert_eq!(tf.as_array().unwrap().len(), 2 + 5);
    assert_eq!(tf[0]["timestamp"], serde_json::json!({"sec": 0, "nsec": 0}));
    // /scene: entities with the expected primitives.
    let ents = v("/scene")["entities"].as_array().unwrap();
    let ent = |id: &str| ents.iter().find(|e| e["id"] == id).unwrap_or_else(|| panic!("entity {id}"));
    assert_eq!(ent("slope")["frame_id"], "slope");
    assert_eq!(ent("slope")["cubes"].as_array().unwrap().len(), 1);
    assert_eq!(ent("grf")["arrows"].as_array().unwrap().len(), 2, "two stance feet");
    let shaft = ent("grf")["arrows"][0]["shaft_length"].as_f64().unwrap();
    let head = ent("grf")["arrows"][0]["head_length"].as_f64().unwrap();
    assert!((shaft + head - 0.01 * (25.0f64 + 400.0).sqrt()).abs() < 1e-9, "0.01 m/N");
    assert_eq!(ent("thrust")["arrows"].as_array().unwrap().len(), 1);
    assert_eq!(ent("feet")["spheres"].as_array().unwrap().len(), 4);
    assert_eq!(ent("link/FR_thigh")["cylinders"].as_array().unwrap().len(), 1);
    assert_eq!(ent("plan")["lines"][0]["points"].as_array().unwrap().len(), 10);
    // Series.
    assert_eq!(v("/grf")["feet"][0]["normal"], 30.0);
    assert_eq!(v("/grf")["feet"][3]["leg"], "HL");
    assert!(v("/cone_use")["feet"][1].get("cone_use").is_none(), "unmeasured: absent");
    assert_eq!(v("/cone_use")["feet"][0]["cone_use"], 0.4);
    let share = v("/thrust")["share_of_weight"].as_f64().unwrap();
    assert!((share - (1000.0f64).sqrt() / 62.0).abs() < 1e-12);
    assert_eq!(v("/joints")["names"][2], "FR_knee");
    assert_eq!(v("/joints")["torque"].as_array().unwrap().len(), 12);
    assert_eq!(v("/body")["speed_along_slope"], 0.15);
    assert_eq!(v("/mpc")["status"], "Converged");
    assert_eq!(v("/mpc")["scp_iterations"], 4);
    assert_eq!(v("/plan")["points"][1][0], 0.0075);

    // wair.run
    let run = run_record(&buf);
    assert_eq!(run["status"], "completed");
    assert_eq!(run["complete"], "true");
    assert_eq!(run["format"], "wair-log/1");
    let cfg: Value = serde_json::from_str(&run["config"]).unwrap();
    assert_eq!(cfg["seed"], 7);

    // And wairlog's own reader agrees.
    let log = wairlog::read_with(&path, wairlog::ReadOptions { scene: true }).unwrap();
    assert_eq!(log.grf.as_ref().unwrap().len() as u64, STEPS);
    assert_eq!(log.joints.as_ref().unwrap().samples[5].angle[0], 0.5);
    assert_eq!(log.joint_names.len(), 12);
    assert_eq!(log.mpc.as_ref().unwrap().len() as u64, STEPS / 20);
    assert_eq!(log.run.as_ref().unwrap().end, Some(RunEnd::Completed));
    assert!(!log.truncated);
    let scene = log.scene.as_ref().unwrap();
    let snap = &scene.samples[0];
    assert_eq!(snap.links.len(), 5);
    assert!((snap.slope_rad - SLOPE_DEG.to_radians()).abs() < 1e-12);
    let f = snap.grf[0].force;
    assert!((f[0] + 5.0).abs() < 1e-9 && (f[2] - 20.0).abs() < 1e-9, "{f:?}");
    let th = snap.thrust.unwrap().force;
    assert!((th[0] + 20.0).abs() < 1e-9 && (th[2] - 5.0).abs() < 1e-9);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_path_is_an_error_naming_it() {
    let path = Path::new("/nonexistent-wair-dir/sub/run.mcap");
    let e = LogWriter::create(path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("/nonexistent-wair-dir/sub/run.mcap"), "{msg}");
    assert!(matches!(e, wairlog::Error::Create { .. }));
    // A directory in the way.
    let dir = tmpdir("dir-in-way");
    let e = LogWriter::create(&dir).unwrap_err();
    assert!(e.to_string().contains(dir.to_str().unwrap()), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn drop_without_finish_leaves_a_complete_partial_file() {
    let dir = tmpdir("drop");
    let path = dir.join("run.mcap");
    let partial = wairlog::writer::partial_path(&path);
    let result = std::panic::catch_unwind(|| {
        let mut w = LogWriter::create(&path).unwrap();
        w.set_config("{}");
        write_all(&mut w);
        panic!("simulated failure inside the loop");
    });
    assert!(result.is_err());
    assert!(!path.exists(), "an unfinished run must not appear under the final name");
    let buf = std::fs::read(&partial).unwrap();
    mcap::read::footer(&buf).expect("footer present");
    let summary = mcap::Summary::read(&buf).unwrap().expect("summary present");
    assert_eq!(summary.stats.unwrap().message_count, write_all_total());
    assert_eq!(mcap::MessageStream::new(&buf).unwrap().count() as u64, write_all_total());
    let run = run_record(&buf);
    assert_eq!(run["status"], "aborted");
    assert_eq!(run["complete"], "false");
    let log = wairlog::read(&partial).unwrap();
    assert_eq!(log.run.unwrap().end, Some(RunEnd::Aborted));
    let _ = std::fs::remove_dir_all(&dir);
}

fn write_all_total() -> u64 {
    5 * STEPS + 2 * (STEPS / 10) + 2 * (STEPS / 20)
}

#[test]
fn end_statuses_are_recorded() {
    let dir = tmpdir("status");
    for (i, end) in [
        RunEnd::Interrupted,
        RunEnd::Error { msg: "QP setup failed".into() },
        RunEnd::Fell { reason: "torso touched the slope".into() },
    ]
    .into_iter()
    .enumerate()
    {
        let path = dir.join(format!("run{i}.mcap"));
        let mut w = LogWriter::create(&path).unwrap();
        w.write_thrust(5, &ThrustSample::new([0.0, 0.0, 1.0], 62.0)).unwrap();
        w.finish(end.clone()).unwrap();
        let buf = std::fs::read(&path).unwrap();
        mcap::read::footer(&buf).expect("footer");
        let run = run_record(&buf);
        assert_eq!(run["status"], end.status());
        assert_eq!(run["detail"], end.detail());
        assert_eq!(run["complete"], "true");
        assert_eq!(run["end_time_ns"], "5");
        let log = wairlog::read(&path).unwrap();
        assert_eq!(log.run.unwrap().end, Some(end));
        assert!(log.grf.is_none(), "a topic without messages is None");
        assert_eq!(log.thrust.unwrap().len(), 1);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn reader_errors_name_the_file() {
    let dir = tmpdir("foreign");
    let text = dir.join("notes.mcap");
    std::fs::write(&text, "this is not an MCAP file\n").unwrap();
    let e = wairlog::read(&text).unwrap_err();
    assert!(matches!(e, wairlog::Error::NotMcap { .. }), "{e}");
    assert!(e.to_string().contains(text.to_str().unwrap()), "{e}");

    let missing = dir.join("missing.mcap");
    let e = wairlog::read(&missing).unwrap_err();
    assert!(matches!(e, wairlog::Error::Read { .. }));
    assert!(e.to_string().contains("missing.mcap"), "{e}");

    // A valid MCAP that is not a wair log.
    let foreign = dir.join("foreign.mcap");
    {
        let mut w =
            mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap())).unwrap();
        let s = w.add_schema("other.Thing", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/grf", "json", &BTreeMap::new()).unwrap();
        let h = mcap::records::MessageHeader { channel_id: c, sequence: 0, log_time: 1, publish_time: 1 };
        w.write_to_known_channel(&h, b"{\"x\":1}").unwrap();
        w.finish().unwrap();
    }
    let e = wairlog::read(&foreign).unwrap_err();
    assert!(matches!(e, wairlog::Error::NotWairLog { .. }), "{e}");
    assert!(e.to_string().contains("foreign.mcap"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn killed_writer_file_is_read_up_to_the_damage() {
    let dir = tmpdir("killed");
    let (path, _) = write_log(&dir, RunEnd::Completed);
    let buf = std::fs::read(&path).unwrap();
    // Cut the file in the middle: no footer, a damaged last record.
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &buf[..buf.len() / 2]).unwrap();
    let log = wairlog::read(&cut).unwrap();
    assert!(log.truncated);
    assert!(log.run.is_none());
    let _ = std::fs::remove_dir_all(&dir);
}
