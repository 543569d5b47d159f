//! The log read back through an independent path: the `mcap` crate's own reader
//! (`Summary::read`, `MessageStream`, `LinearReader`), `serde_json::Value` checked against the
//! jsonschema stored in the file for the wair topics, and `prost` with the SDK's message types for
//! the protobuf scene — not wairlog's reader. Then the file policy (partial name, drop, end
//! status), determinism, write errors, and wairlog's reader errors (foreign, damaged, old format).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use foxglove::messages::{FrameTransforms, SceneUpdate};
use mcap::records::Record;
use prost::Message as _;
use serde_json::Value;
use wairlog::{
    ns_from_secs, BodySample, ConeSample, EstimateSample, GrfSample, JointSample, LinkShape, LinkVisual,
    LogWriter, MpcSample, PlanSample, Pose, RunEnd, SceneFrame, ThrustSample,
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
        profile: Vec::new(),
    }
}

/// Writes every topic for `steps` ms; returns the expected per-topic counts.
fn write_steps(w: &mut LogWriter, steps: u64) -> BTreeMap<&'static str, u64> {
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        let ns = ns_from_secs(t);
        let c = k % 250 < 125;
        w.write(ns, &GrfSample::new([c, !c, !c, c], [[1.0, 2.0, 30.0]; 4], [[0.1 * t, 0.0, 0.0]; 4]))
            .unwrap();
        w.write(ns, &ConeSample::new(1.0, [c, !c, !c, c], [Some(0.4), None, None, Some(0.5)])).unwrap();
        w.write(ns, &ThrustSample::new([-30.0, 0.0, 10.0], 62.0)).unwrap();
        let q = [0.1 * k as f64; 12];
        w.write(ns, &JointSample::new(q, [0.5; 12], [1.5; 12])).unwrap();
        w.write(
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
            w.write(
                ns,
                &MpcSample { solve_ms: 3.5, status: "Converged".into(), scp_iterations: 4, max_defect: 1e-7 },
            )
            .unwrap();
            w.write(
                ns,
                &PlanSample {
                    t0: t,
                    dt: vec![0.0, 0.05],
                    points: vec![[0.0, 0.0, 0.2585].into(), [0.0075, 0.0, 0.2585].into()],
                    thrust: vec![[-30.0, 0.0, 10.0].into(); 2],
                },
            )
            .unwrap();
        }
    }
    BTreeMap::from([
        ("/grf", steps),
        ("/cone_use", steps),
        ("/thrust", steps),
        ("/joints", steps),
        ("/body", steps),
        ("/tf", steps.div_ceil(10)),
        ("/scene", steps.div_ceil(10)),
        ("/terrain", 1),
        ("/mpc", steps.div_ceil(20)),
        ("/plan", steps.div_ceil(20)),
    ])
}

fn write_all(w: &mut LogWriter) -> BTreeMap<&'static str, u64> {
    write_steps(w, STEPS)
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
    let want = [
        ("/tf", "protobuf", "foxglove.FrameTransforms", "protobuf"),
        ("/scene", "protobuf", "foxglove.SceneUpdate", "protobuf"),
        ("/terrain", "protobuf", "foxglove.SceneUpdate", "protobuf"),
        ("/grf", "json", "wair.Grf", "jsonschema"),
        ("/cone_use", "json", "wair.ConeUse", "jsonschema"),
        ("/thrust", "json", "wair.Thrust", "jsonschema"),
        ("/joints", "json", "wair.Joints", "jsonschema"),
        ("/body", "json", "wair.Body", "jsonschema"),
        ("/mpc", "json", "wair.Mpc", "jsonschema"),
        ("/plan", "json", "wair.Plan", "jsonschema"),
    ];
    assert_eq!(topics.len(), want.len(), "{topics:?}");
    for (topic, menc, schema, senc) in want {
        let (m, n, e) = &topics[topic];
        assert_eq!((m.as_str(), n.as_str(), e.as_str()), (menc, schema, senc), "{topic}");
    }
    let stats = summary.stats.as_ref().expect("statistics");
    let total: u64 = expected.values().sum();
    assert_eq!(stats.message_count, total);
    assert_eq!(stats.channel_count, 10);
    assert_eq!(stats.metadata_count, 1);
    for (id, n) in &stats.channel_message_counts {
        let topic = summary.channels[id].topic.as_str();
        assert_eq!(*n, expected[topic], "stats of {topic}");
    }
    assert_eq!(stats.message_end_time, ns_from_secs((STEPS - 1) as f64 * 1e-3));

    // Stream: count messages; the first of each topic as untyped JSON or as SDK protobuf.
    let mut counted: BTreeMap<String, u64> = BTreeMap::new();
    let mut first: BTreeMap<String, (u64, Vec<u8>)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        *counted.entry(m.channel.topic.clone()).or_default() += 1;
        assert_eq!(m.publish_time, m.log_time, "publish time = log time = sim time");
        if m.channel.message_encoding == "json" {
            // Every JSON message conforms to the schema registered for its channel.
            let schema: Value = serde_json::from_slice(&m.channel.schema.as_ref().unwrap().data).unwrap();
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            check(&schema, &v, &m.channel.topic).unwrap();
        }
        first.entry(m.channel.topic.clone()).or_insert((m.log_time, m.data.to_vec()));
    }
    for (topic, n) in &expected {
        assert_eq!(counted[*topic], *n, "{topic}");
    }
    let v = |t: &str| -> Value { serde_json::from_slice(&first[t].1).unwrap() };
    // /tf: world → slope is a rotation about y by −θ; slope → body.
    let tf = FrameTransforms::decode(&first["/tf"].1[..]).unwrap();
    assert_eq!(tf.transforms.len(), 2);
    assert_eq!(
        (tf.transforms[0].parent_frame_id.as_str(), tf.transforms[0].child_frame_id.as_str()),
        ("world", "slope")
    );
    let qy = tf.transforms[0].rotation.unwrap().y;
    assert!((qy - (-SLOPE_DEG.to_radians() / 2.0).sin()).abs() < 1e-12);
    assert_eq!(tf.transforms[1].child_frame_id, "body");
    assert_eq!(first["/tf"].0, 0);
    // /terrain: the slope, frame-locked, with its angle.
    let terrain = SceneUpdate::decode(&first["/terrain"].1[..]).unwrap();
    let slope = &terrain.entities[0];
    assert_eq!((slope.id.as_str(), slope.frame_id.as_str(), slope.frame_locked), ("slope", "slope", true));
    assert_eq!(slope.cubes.len(), 1);
    assert_eq!(slope.metadata[0].key, "slope_deg");
    assert!((slope.metadata[0].value.parse::<f64>().unwrap() - SLOPE_DEG).abs() < 1e-9);
    // /scene: entities with the expected primitives.
    let scene = SceneUpdate::decode(&first["/scene"].1[..]).unwrap();
    let ent = |id: &str| scene.entities.iter().find(|e| e.id == id).unwrap_or_else(|| panic!("entity {id}"));
    assert!(scene.entities.iter().all(|e| e.id != "slope"), "the slope is on /terrain only");
    assert_eq!(ent("grf").arrows.len(), 2, "two stance feet");
    let a = &ent("grf").arrows[0];
    assert!((a.shaft_length + a.head_length - 0.01 * (25.0f64 + 400.0).sqrt()).abs() < 1e-9, "0.01 m/N");
    assert_eq!(ent("thrust").arrows.len(), 1);
    assert_eq!(ent("feet").spheres.len(), 4);
    assert_eq!(ent("link/FR_thigh").cylinders.len(), 1);
    assert_eq!(ent("plan").lines[0].points.len(), 10);
    assert_eq!(ent("feet").timestamp.unwrap().sec(), 0);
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
    assert_eq!(v("/plan")["points"][1]["x"], 0.0075);

    // wair.run
    let run = run_record(&buf);
    assert_eq!(run["status"], "completed");
    assert_eq!(run["complete"], "true");
    assert_eq!(run["format"], "wair-log/2");
    let cfg: Value = serde_json::from_str(&run["config"]).unwrap();
    assert_eq!(cfg["seed"], 7);

    // And wairlog's own reader agrees.
    let log = wairlog::read_with(&path, wairlog::ReadOptions { scene: true }).unwrap();
    assert_eq!(log.grf.as_ref().unwrap().len() as u64, STEPS);
    assert_eq!(log.joints.as_ref().unwrap().samples[5].angle[0], 0.5);
    assert_eq!(log.joint_names.len(), 12);
    assert_eq!(log.mpc.as_ref().unwrap().len() as u64, STEPS / 20);
    assert_eq!(log.plan.as_ref().unwrap().samples[0].points[1].x, 0.0075);
    assert_eq!(log.run.as_ref().unwrap().end, Some(RunEnd::Completed));
    assert!(!log.truncated);
    assert!((log.slope_rad.unwrap() - SLOPE_DEG.to_radians()).abs() < 1e-12);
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
fn two_runs_that_log_the_same_messages_give_identical_bytes() {
    let dir = tmpdir("determinism");
    let write = |name: &str| {
        let path = dir.join(name);
        let mut w = LogWriter::create(&path).unwrap();
        w.set_config(r#"{"slope_deg":45.0}"#);
        // 3 s: several 1 MiB chunks, so chunking and zstd are exercised.
        write_steps(&mut w, 3000);
        w.finish(RunEnd::Completed).unwrap();
        std::fs::read(&path).unwrap()
    };
    let (a, b) = (write("a.mcap"), write("b.mcap"));
    let chunks = mcap::Summary::read(&a).unwrap().unwrap().stats.unwrap().chunk_count;
    assert!(chunks >= 2, "only {chunks} chunk(s): the test must cover several");
    assert_eq!(a.len(), b.len());
    assert!(a == b, "first difference at byte {:?}", a.iter().zip(&b).position(|(x, y)| x != y));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_topic_added_later_reads_back_generically() {
    let dir = tmpdir("estimate");
    let path = dir.join("run.mcap");
    let mut w = LogWriter::create(&path).unwrap();
    for k in 0..5 {
        let t = 0.02 * k as f64;
        let s = EstimateSample {
            t,
            height_est: 0.25 + 0.001 * k as f64,
            slope_true_deg: 45.0,
            ..Default::default()
        };
        w.write(ns_from_secs(t), &s).unwrap();
    }
    assert_eq!(w.message_count("/estimate"), 5);
    w.finish(RunEnd::Completed).unwrap();
    let series = wairlog::read_topic::<EstimateSample>(&path).unwrap().expect("/estimate present");
    assert_eq!(series.len(), 5);
    assert_eq!(series.samples[3].height_est, 0.253);
    assert_eq!(wairlog::read(&path).unwrap().estimate.unwrap().samples[4].slope_true_deg, 45.0);
    assert!(wairlog::read_topic::<GrfSample>(&path).unwrap().is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(target_os = "linux")]
#[test]
fn a_failing_disk_surfaces_as_a_write_error_naming_the_file() {
    // `<path>.partial` is a symlink to /dev/full: every write of the file fails with ENOSPC. The
    // SDK only logs a warning when its sink fails; wairlog must return the error.
    let dir = tmpdir("full");
    let path = dir.join("run.mcap");
    std::os::unix::fs::symlink("/dev/full", wairlog::writer::partial_path(&path)).unwrap();
    let mut w = LogWriter::create(&path).unwrap();
    let mut err = None;
    'run: for k in 0..20_000u64 {
        let ns = k * 1_000_000;
        for r in [
            w.write(ns, &ThrustSample::new([-30.0, 0.0, 10.0], 62.0)),
            w.write(ns, &JointSample::new([0.1 * k as f64; 12], [0.5; 12], [1.5; 12])),
        ] {
            if let Err(e) = r {
                err = Some((k, e));
                break 'run;
            }
        }
    }
    let (k, e) = err.expect("20 s of messages into /dev/full gave no error");
    assert!(matches!(e, wairlog::Error::Write { .. }), "{e}");
    assert!(e.to_string().contains("run.mcap.partial"), "{e}");
    eprintln!("write error surfaced at step {k}: {e}");
    assert!(k < 20_000, "error surfaced at step {k}");
    // Once failed, the writer stays failed, and finish says so too.
    assert!(w.write(0, &ThrustSample::default()).is_err());
    let e = w.finish(RunEnd::Completed).unwrap_err();
    assert!(matches!(e, wairlog::Error::Write { .. }), "{e}");
    assert!(!path.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A log as wairlog wrote it before the SDK (`wair-log/1`): JSON scene with a jsonschema.
fn old_format_log(path: &Path, with_run_record: bool) {
    let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(path).unwrap())).unwrap();
    let s = w.add_schema("foxglove.SceneUpdate", "jsonschema", br#"{"type":"object"}"#).unwrap();
    let c = w.add_channel(s, "/scene", "json", &BTreeMap::new()).unwrap();
    let g = w.add_schema("wair.Grf", "jsonschema", br#"{"type":"object"}"#).unwrap();
    let cg = w.add_channel(g, "/grf", "json", &BTreeMap::new()).unwrap();
    let h =
        |channel_id| mcap::records::MessageHeader { channel_id, sequence: 0, log_time: 1, publish_time: 1 };
    w.write_to_known_channel(&h(cg), br#"{"feet":[]}"#).unwrap();
    w.write_to_known_channel(&h(c), br#"{"deletions":[],"entities":[]}"#).unwrap();
    if with_run_record {
        let meta = BTreeMap::from([
            ("format".to_owned(), "wair-log/1".to_owned()),
            ("status".to_owned(), "completed".to_owned()),
        ]);
        w.write_metadata(&mcap::records::Metadata { name: "wair.run".into(), metadata: meta }).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn an_old_format_log_is_a_clear_error_naming_the_file() {
    let dir = tmpdir("old");
    for with_run in [true, false] {
        let path = dir.join(format!("old-{with_run}.mcap"));
        old_format_log(&path, with_run);
        let e = wairlog::read(&path).unwrap_err();
        assert!(matches!(e, wairlog::Error::OldFormat { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains(path.to_str().unwrap()) && msg.contains("wair-log/1"), "{msg}");
        assert!(msg.contains("wair-log/2"), "{msg}");
    }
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
    5 * STEPS + 2 * (STEPS / 10) + 1 + 2 * (STEPS / 20)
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
        w.write(5, &ThrustSample::new([0.0, 0.0, 1.0], 62.0)).unwrap();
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

/// A writer killed mid-run leaves its finished chunks and part of the next, without summary or
/// footer. A 3 s log (several chunks) cut in the middle of its second chunk: wairlog flags the
/// file truncated, finds no `wair.run`, and reads a prefix of what was written — every message of
/// the chunks that end before the cut, and of the cut chunk at most what the zstd stream yields
/// before the damage — checked per topic against the uncut file read through the mcap crate,
/// with the recovered samples' times and values.
#[test]
fn killed_writer_file_is_read_up_to_the_damage() {
    let dir = tmpdir("killed");
    let path = dir.join("run.mcap");
    let mut w = LogWriter::create(&path).unwrap();
    w.set_config("{}");
    write_steps(&mut w, 3000);
    w.finish(RunEnd::Completed).unwrap();
    let buf = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&buf).unwrap().expect("summary");
    let chunks = &summary.chunk_indexes;
    assert!(chunks.len() >= 2, "only {} chunk(s): the cut must fall after a complete one", chunks.len());
    let second = &chunks[1];
    let cut_at = second.chunk_start_offset + second.chunk_length / 2;
    let in_chunks = |keep: &dyn Fn(&mcap::records::ChunkIndex) -> bool| -> u64 {
        chunks.iter().filter(|c| keep(c)).map(|c| summary.stream_chunk(&buf, c).unwrap().count() as u64).sum()
    };
    let complete = in_chunks(&|c| c.chunk_start_offset + c.chunk_length <= cut_at);
    let begun = in_chunks(&|c| c.chunk_start_offset < cut_at);
    // every message of the uncut file, in file (= write) order
    let order: Vec<String> =
        mcap::MessageStream::new(&buf).unwrap().map(|m| m.unwrap().channel.topic.clone()).collect();

    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &buf[..cut_at as usize]).unwrap();
    let log = wairlog::read(&cut).unwrap();
    assert!(log.truncated);
    assert!(log.run.is_none());
    let read: u64 = log.message_counts.values().sum();
    println!(
        "cut at byte {cut_at} of {}: {read} messages read; {complete} in complete chunks, {begun} in chunks begun before the cut, {} in all",
        buf.len(),
        order.len()
    );
    assert!(read >= complete && read <= begun, "{read} messages, not in [{complete}, {begun}]");
    let mut prefix: BTreeMap<String, u64> = BTreeMap::new();
    for topic in &order[..read as usize] {
        *prefix.entry(topic.clone()).or_default() += 1;
    }
    assert_eq!(log.message_counts, prefix, "not the first {read} messages written");
    // the series hold those messages: step k at k ms with its values (to 1 ulp: serde_json's
    // default float parsing is not exactly round-trip; its `float_roundtrip` feature would be)
    let joints = log.joints.as_ref().expect("/joints");
    assert_eq!(joints.len() as u64, prefix["/joints"]);
    for (k, (&t, s)) in joints.t_ns.iter().zip(&joints.samples).enumerate() {
        let want = 0.1 * k as f64;
        assert_eq!(t, ns_from_secs(k as f64 * 1e-3), "/joints sample {k}");
        assert!(
            (s.angle[0] - want).abs() <= f64::EPSILON * want,
            "/joints sample {k}: {} vs {want}",
            s.angle[0]
        );
    }
    let grf = log.grf.as_ref().expect("/grf");
    assert_eq!(grf.len() as u64, prefix["/grf"]);
    assert!(grf.samples.iter().all(|g| g.feet[0].normal == 30.0));
    assert_eq!(log.mpc.as_ref().map(|s| s.len() as u64), prefix.get("/mpc").copied());
    let _ = std::fs::remove_dir_all(&dir);
}
