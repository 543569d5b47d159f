//! Report tests on tiny synthetic logs written with `wairlog::LogWriter`.

use std::path::{Path, PathBuf};

use wairlog::{
    ns_from_secs, GrfSample, JointSample, LinkShape, LinkVisual, LogWriter, Pose, RunEnd, SceneFrame,
    ThrustSample,
};

use super::*;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// Which topics a synthetic log gets.
#[derive(Clone, Copy)]
struct Topics {
    grf: bool,
    joints: bool,
    thrust: bool,
    scene: bool,
}

const ALL: Topics = Topics { grf: true, joints: true, thrust: true, scene: true };

/// Writes `wair-<slope>deg.mcap` in `dir`: 1 s of a trot-like foot pattern at 200 Hz.
fn synthetic_log(dir: &Path, slope_deg: f64, topics: Topics) -> PathBuf {
    let path = dir.join(format!("wair-{slope_deg}deg.mcap"));
    let mut w = LogWriter::create(&path).expect("create");
    w.set_config(format!(r#"{{"slope_deg": {slope_deg}, "mu": 1.0}}"#));
    let mut links = vec![LinkVisual {
        name: "torso".into(),
        shape: LinkShape::Box,
        pose: Pose::IDENTITY,
        size: [0.4, 0.1, 0.08],
        color: [0.3, 0.3, 0.3, 1.0],
    }];
    for leg in wairlog::LEG_NAMES {
        links.push(LinkVisual {
            name: format!("{leg}_thigh"),
            shape: LinkShape::Cylinder,
            pose: Pose::IDENTITY,
            size: [0.02, 0.02, 0.2],
            color: [0.1, 0.1, 0.1, 1.0],
        });
    }
    for k in 0..200 {
        let t = k as f64 * 0.005;
        let ns = ns_from_secs(t);
        let phase = (t / 0.25) as usize % 2;
        let contact = [phase == 0, phase == 1, phase == 1, phase == 0];
        let s = (t * 4.0 * std::f64::consts::PI).sin().abs();
        let pos: [[f64; 3]; 4] = std::array::from_fn(|i| {
            let x = [0.2, 0.2, -0.2, -0.2][i] + 0.15 * t;
            [x, [-0.05, 0.05, -0.05, 0.05][i], if contact[i] { 0.0 } else { 0.05 * s }]
        });
        let force: [[f64; 3]; 4] =
            std::array::from_fn(|i| if contact[i] { [-5.0, 0.0, 15.0 + 5.0 * s] } else { [0.0; 3] });
        if topics.grf {
            w.write(ns, &GrfSample::new(contact, force, pos)).expect("grf");
        }
        if topics.joints {
            let a: [f64; 12] = std::array::from_fn(|j| 0.1 * j as f64 + 0.2 * s);
            w.write(ns, &JointSample::new(a, [0.0; 12], a.map(|x| 3.0 * x))).expect("joints");
        }
        if topics.thrust {
            w.write(ns, &ThrustSample::new([-10.0 * s, 0.0, 2.0], 62.0)).expect("thrust");
        }
        if topics.scene && k % 10 == 0 {
            let body =
                Pose { position: [0.15 * t, 0.0, 0.26], orientation: wairlog::geometry::QUAT_IDENTITY };
            let mut frame = SceneFrame {
                slope_rad: slope_deg.to_radians(),
                body,
                links: links.clone(),
                feet: pos,
                contact,
                grf: force,
                cone_use: [None; 4],
                thrust: [-10.0, 0.0, 2.0],
                planned_path: Vec::new(),
                profile: Vec::new(),
            };
            frame.links[0].pose = body;
            for (i, l) in frame.links.iter_mut().skip(1).enumerate() {
                l.pose.position = [pos[i][0], pos[i][1], 0.13];
            }
            w.write_scene(ns, &frame).expect("scene");
        }
    }
    w.finish(RunEnd::Completed).expect("finish")
}

fn args(from: Vec<PathBuf>, out: PathBuf) -> ReportArgs {
    ReportArgs { from, out, window: None, snapshots: 3 }
}

const FIGURES: [&str; 6] =
    ["grf_cone", "swing_paths", "front_joint_angles", "front_joint_torques", "thrust", "snapshots"];

fn assert_nonempty(path: &Path) {
    let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    assert!(len > 1000, "{} missing or tiny ({len} bytes)", path.display());
}

#[test]
fn missing_file_is_an_input_error_naming_it() {
    let d = scratch("missing");
    let missing = d.join("no-such-run.mcap");
    let e = generate(&args(vec![missing.clone()], d.join("figs"))).expect_err("must fail");
    assert!(e.downcast_ref::<InputError>().is_some(), "not an InputError: {e:#}");
    assert!(format!("{e:#}").contains("no-such-run.mcap"), "{e:#}");
}

#[test]
fn foreign_file_is_an_input_error_naming_it() {
    let d = scratch("foreign");
    let f = d.join("notes.mcap");
    std::fs::write(&f, "not a log").expect("write");
    let e = generate(&args(vec![f], d.join("figs"))).expect_err("must fail");
    assert!(e.downcast_ref::<InputError>().is_some(), "not an InputError: {e:#}");
    assert!(format!("{e:#}").contains("notes.mcap"), "{e:#}");
    let empty = scratch("foreign-empty-dir");
    let e = generate(&args(vec![empty.clone()], d.join("figs"))).expect_err("must fail");
    assert!(format!("{e:#}").contains(&empty.display().to_string()), "{e:#}");
}

#[test]
fn all_figures_from_synthetic_logs() {
    let d = scratch("all");
    synthetic_log(&d, 0.0, ALL);
    synthetic_log(&d, 30.0, ALL);
    // A partial file must be ignored.
    std::fs::write(d.join("wair-60deg.mcap.partial"), "half").expect("write");
    let out = d.join("figs");
    let o = generate(&args(vec![d.clone()], out.clone())).expect("report");
    assert!(o.skipped.is_empty(), "{:?}", o.skipped);
    for name in FIGURES {
        assert_nonempty(&out.join(format!("{name}.png")));
        assert_nonempty(&out.join(format!("{name}.svg")));
    }
    assert_eq!(o.written.len(), 2 * FIGURES.len());
}

#[test]
fn log_without_topics_skips_their_figures() {
    let d = scratch("partial-topics");
    let log = synthetic_log(&d, 45.0, Topics { grf: false, joints: true, thrust: true, scene: false });
    let out = d.join("figs");
    let o = generate(&args(vec![log], out.clone())).expect("report");
    let skipped: Vec<&str> = o.skipped.iter().map(|s| s.0).collect();
    assert_eq!(skipped, ["grf_cone", "swing_paths", "snapshots"]);
    for name in ["front_joint_angles", "front_joint_torques", "thrust"] {
        assert_nonempty(&out.join(format!("{name}.png")));
    }
    assert!(!out.join("grf_cone.png").exists());
}

#[test]
fn swings_are_split_at_contact() {
    let s: Vec<GrfSample> = (0..30)
        .map(|k| {
            let c = !(5..15).contains(&k) && k != 20;
            let x = 0.01 * k as f64;
            GrfSample::new([c; 4], [[0.0; 3]; 4], [[x, 0.0, if c { 0.0 } else { 0.03 }]; 4])
        })
        .collect();
    let sw = contact::swings_of(&s, 0);
    assert_eq!(sw.len(), 1, "the one-sample gap at k = 20 is chatter");
    assert_eq!(sw[0].len(), 10);
    assert_eq!(sw[0][0], (0.0, 0.03));
    assert!((sw[0][9].0 - 0.09).abs() < 1e-12);
}

#[test]
fn helpers() {
    assert_eq!(range([1.0, f64::NAN, 3.0]), 0.9..3.1);
    assert_eq!(range([]), -1.0..1.0);
    assert_eq!(stride(10, 3), 4);
    assert_eq!(stride(2, 3), 1);
    assert_eq!(grid(5), (2, 3));
    assert_eq!(slope_from_name(Path::new("a/wair-45deg.mcap")), Some(45.0));
    assert_eq!(summary_path(Path::new("a/wair-45deg.mcap")), Path::new("a/wair-45deg.summary.json"));
    assert_eq!(fmt_num(45.0), "45");
}
