//! `wair-cli plan --json`: one JSON line with the keys the issue names, from a real solve;
//! bad input exits 2 naming the flag.
use std::process::Command;

#[test]
fn plan_json_has_the_keys_and_converges_on_flat_ground() {
    let out = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["plan", "--slope", "0", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 1, "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "status",
        "scp_iterations",
        "max_defect",
        "max_cone_use",
        "mean_thrust_n",
        "peak_thrust_n",
        "solve_ms",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {text}");
    }
    assert_eq!(v["status"], "converged");
    assert!(v["max_defect"].as_f64().unwrap() <= 1e-6);
    assert!(v["max_cone_use"].as_f64().unwrap() <= 1.0 + 1e-6);
    // the paper-form defect is reported next to it, with its rotation drift (README, Collocation)
    let full = v["max_defect_full"].as_f64().unwrap();
    assert!(full >= v["max_defect"].as_f64().unwrap() && full < 1e-3, "{full}");
}

/// The torso transcription from the CLI: converged, paper-form defect over its 18 entries ≤ 1e-6.
#[test]
fn plan_torso_formulation_converges_at_45_degrees() {
    let out = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["plan", "--slope", "45", "--formulation", "torso", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "converged", "{v}");
    assert!(v["max_defect_full"].as_f64().unwrap() <= 1e-6, "{v}");
    let bad = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["plan", "--formulation", "fast"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--formulation"));
}

#[test]
fn plan_rejects_zero_knots() {
    let out = Command::new(env!("CARGO_BIN_EXE_wair-cli")).args(["plan", "--knots", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--knots"));
}

/// `--lean`: a thrust-less leaned plan at 30° converges with no thrust at any knot (the same plan
/// with the thrusters allowed uses them: mean 3.04 N, peak 5.08 N measured); a lean outside
/// [0, 1] exits 2 naming it.
#[test]
fn plan_lean_converges_without_thrust_and_rejects_bad_values() {
    let plan = |extra: &[&str]| -> serde_json::Value {
        let out = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
            .args(["plan", "--slope", "30", "--lean", "1", "--formulation", "torso", "--json"])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let v = plan(&["--no-thrust"]);
    assert_eq!(v["status"], "converged", "{v}");
    assert!(v["max_cone_use"].as_f64().unwrap() <= 1.0 + 1e-6, "{v}");
    // thrust_max = 0 bounds every knot's thrust to exactly zero
    assert_eq!(v["peak_thrust_n"].as_f64(), Some(0.0), "{v}");
    assert_eq!(v["mean_thrust_n"].as_f64(), Some(0.0), "{v}");
    let with = plan(&[]);
    assert_eq!(with["status"], "converged", "{with}");
    assert!(with["mean_thrust_n"].as_f64().unwrap() > 1.0, "the plan with thrusters uses none: {with}");
    let bad = Command::new(env!("CARGO_BIN_EXE_wair-cli")).args(["plan", "--lean", "1.5"]).output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("lean"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
