//! The default 45° closed loop (`wair-cli simulate`'s defaults) against its summary recorded at
//! commit `1603d67`, before colloc was restructured around `trait Transcription`:
//! every number but the timing fields must be bit-identical.
//!
//! Ignored by default: it pins the closed loop as it was at `1603d67`, so any intended change of
//! the closed loop (its estimator, the MPC's slope, …) changes the numbers. Run it when
//! restructuring code the closed loop depends on:
//! `cargo test --release -p wair-tests --test restructure_digest -- --ignored`.
use wair::{RunHooks, Scenario};

/// `wair-cli simulate --quiet --no-log --summary X.json` at `1603d67`, without the timing
/// fields (`mpc_ms_*`, `mpc_init_ms`, `wall_time_s`, `real_time_factor`).
const RECORDED: &str = r#"{"slope_deg": 45.0, "climbed_m": 2.0000210763565467, "mean_speed_mps": 0.13836188698419555, "fell": false, "fall_reason": "", "max_cone_use": 1.0000000000000002, "cone_limit_fraction": 0.005963791267305644, "cone_limit_in_planned_swing": 1, "p99_cone_use": 0.8917720692465492, "max_slip_m": 0.003621932592147314, "mean_thrust_n": 12.393096075310106, "peak_thrust_n": 17.401329429328865, "thrust_share": 0.1998912256175903, "peak_joint_torque_nm": 6.0949208812467015, "mpc_ticks": 721, "scp_iterations_mean": 1.0, "qp_failures": 0, "sim_time_s": 14.455, "seed": 0, "thrust": true, "mu": 1.0, "mu_plan": 0.7, "lean": 1.0, "reference_height_m": 0.2585, "gait": "trot", "mpc_formulation": "torso", "reached_distance": true, "end": "completed", "peak_cone_use_per_leg": [1.0000000000000002, 1.0000000000000002, 1.0000000000000002, 1.0000000000000002], "peak_torque_per_leg_nm": [5.468751804460276, 5.53070261245492, 6.0949208812467015, 6.032822462991589], "stances": 116, "mpc_status_counts": {"max_iterations": 721}}"#;

const TIMING: [&str; 6] =
    ["mpc_ms_p50", "mpc_ms_p99", "mpc_ms_max", "mpc_init_ms", "wall_time_s", "real_time_factor"];

/// Every leaf of `a` equals the one of `b` (numbers by their bits); returns the paths that differ.
fn diff(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in x {
                if TIMING.contains(&k.as_str()) {
                    continue;
                }
                match y.get(k) {
                    Some(w) => diff(&format!("{path}.{k}"), v, w, out),
                    None => out.push(format!("{path}.{k} missing")),
                }
            }
            for k in y.keys() {
                if !x.contains_key(k) && !TIMING.contains(&k.as_str()) {
                    out.push(format!("{path}.{k} not recorded"));
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                diff(&format!("{path}[{i}]"), v, w, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (p, q) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
            if p.to_bits() != q.to_bits() {
                out.push(format!("{path}: {p:e} vs recorded {q:e}"));
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{path}: {a} vs recorded {b}")),
    }
}

#[test]
#[ignore = "pins the closed loop at 1603d67; run with --ignored when restructuring"]
fn default_closed_loop_summary_is_unchanged() {
    let mut s = Scenario::default();
    s.output.no_log = true;
    let d = std::env::temp_dir().join(format!("wair-digest-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    s.output.summary = Some(d.join("default.summary.json"));
    let summary = wair::run(&s, &RunHooks::default()).expect("run").summary;
    let got = serde_json::to_value(&summary).unwrap();
    let want: serde_json::Value = serde_json::from_str(RECORDED).unwrap();
    let mut out = vec![];
    diff("summary", &got, &want, &mut out);
    assert!(out.is_empty(), "closed loop changed:\n{}", out.join("\n"));
}
