//! `estimator = "truth"` reproduces the closed loop of the revision before the onboard controller
//! existed — commit `74efdd5`, the plant's true state handed to the MPC and the legs — bit for
//! bit: every summary number but the timing fields. This is what proves that moving the leg
//! controller into `onboard`, the MPC onto its worker thread and the metrics into `sim` changed
//! no arithmetic.
//!
//! Two things did change on purpose and are pinned here to their old values: the stance damping
//! (default 0.15 now, 0.3 then — `leg_control.kd_stance`) and the terrain settings, default since
//! the foothold map and the touchdown seek (each foot's cone about the plane, the stance started
//! on the schedule: `configs/single-plane.toml`, laid over the thrust-less recipe too). The summaries
//! below were recorded with `wair-cli simulate --quiet --no-log` at `74efdd5`. (The switch of the
//! knee-leg trigonometry from the platform's libm to the `libm` crate, one commit earlier, moved
//! these numbers by at most 1.5e-12 relative at 0–90° and 1.5e-8 at 135°; see that commit.)
use wair::{Estimator, RunHooks, Scenario};

const TIMING: [&str; 6] =
    ["mpc_ms_p50", "mpc_ms_p99", "mpc_ms_max", "mpc_init_ms", "wall_time_s", "real_time_factor"];

/// Default 45° at `74efdd5`.
const S45: &str = r#"{"slope_deg": 45.0, "climbed_m": 2.0000210763567927, "mean_speed_mps": 0.13836188698421256, "fell": false, "fall_reason": "", "max_cone_use": 1.0000000000000002, "cone_limit_fraction": 0.005963791267305644, "cone_limit_in_planned_swing": 1, "p99_cone_use": 0.8917720692465906, "max_slip_m": 0.003621932592147314, "mean_thrust_n": 12.39309607530536, "peak_thrust_n": 17.401329429328865, "thrust_share": 0.19989122561751374, "peak_joint_torque_nm": 6.094920881247762, "mpc_ticks": 721, "scp_iterations_mean": 1.0, "qp_failures": 0, "sim_time_s": 14.455, "seed": 0, "thrust": true, "mu": 1.0, "mu_plan": 0.7, "lean": 1.0, "reference_height_m": 0.2585, "gait": "trot", "mpc_formulation": "torso", "reached_distance": true, "end": "completed", "peak_cone_use_per_leg": [1.0000000000000002, 1.0000000000000002, 1.0000000000000002, 1.0000000000000002], "peak_torque_per_leg_nm": [5.468751804461222, 5.530702612464411, 6.094920881247762, 6.032822462979283], "stances": 116, "mpc_status_counts": {"max_iterations": 721}}"#;
/// 135° overhang at `74efdd5`.
const S135: &str = r#"{"slope_deg": 135.0, "climbed_m": 2.0000181417077787, "mean_speed_mps": 0.15958015971497477, "fell": false, "fall_reason": "", "max_cone_use": 1.0000000000000004, "cone_limit_fraction": 0.023915510168455965, "cone_limit_in_planned_swing": 2, "p99_cone_use": 1.0, "max_slip_m": 0.002597569133577482, "mean_thrust_n": 63.8539891533922, "peak_thrust_n": 68.06729317419347, "thrust_share": 1.0299163401042624, "peak_joint_torque_nm": 2.1369367164486577, "mpc_ticks": 625, "scp_iterations_mean": 1.0, "qp_failures": 0, "sim_time_s": 12.533, "seed": 0, "thrust": true, "mu": 1.0, "mu_plan": 0.7, "lean": 1.0, "reference_height_m": 0.2585, "gait": "trot", "mpc_formulation": "torso", "reached_distance": true, "end": "completed", "peak_cone_use_per_leg": [1.0000000000000004, 1.0000000000000002, 1.0000000000000002, 1.0000000000000002], "peak_torque_per_leg_nm": [2.1369367164486577, 1.7841362046143643, 1.286360584086069, 1.757030120032095], "stances": 118, "mpc_status_counts": {"max_iterations": 625}}"#;
/// The thrust-less recipe at 30° at `74efdd5`.
const TL30: &str = r#"{"slope_deg": 30.0, "climbed_m": 2.0000549147773805, "mean_speed_mps": 0.12246233864666792, "fell": false, "fall_reason": "", "max_cone_use": 1.0000000000000004, "cone_limit_fraction": 0.025801265428897418, "cone_limit_in_planned_swing": 0, "p99_cone_use": 1.0, "max_slip_m": 0.0027897465868751596, "mean_thrust_n": 0.0, "peak_thrust_n": 0.0, "thrust_share": 0.0, "peak_joint_torque_nm": 6.179689805469055, "mpc_ticks": 815, "scp_iterations_mean": 1.0, "qp_failures": 0, "sim_time_s": 16.332, "seed": 0, "thrust": false, "mu": 1.0, "mu_plan": 0.85, "lean": 1.0, "reference_height_m": 0.2, "gait": "walking_trot", "mpc_formulation": "torso", "reached_distance": true, "end": "completed", "peak_cone_use_per_leg": [1.0000000000000004, 1.0000000000000004, 1.0000000000000004, 1.0000000000000002], "peak_torque_per_leg_nm": [5.427472382306373, 5.385885080986403, 6.179689805469055, 6.084251251488388], "stances": 134, "mpc_status_counts": {"max_iterations": 815}}"#;

/// Every recorded leaf equals the new one (numbers by their bits); returns the paths that differ.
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
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                diff(&format!("{path}[{i}]"), v, w, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (p, q) = (x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN));
            if p.to_bits() != q.to_bits() {
                out.push(format!("{path}: {p:e} recorded, {q:e} now"));
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{path}: {a} recorded, {b} now")),
    }
}

fn check(name: &str, mut sc: Scenario, recorded: &str) {
    sc.estimator = Estimator::Truth;
    sc.leg_control.kd_stance = [0.3; 3];
    sc.output.no_log = true;
    let dir = std::env::temp_dir().join(format!("wair-truth-digest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    sc.output.summary = Some(dir.join(format!("{name}.summary.json")));
    let s = wair::run(&sc, &RunHooks::default()).expect("run").summary;
    let now = serde_json::to_value(&s).unwrap();
    let then: serde_json::Value = serde_json::from_str(recorded).unwrap();
    let mut out = Vec::new();
    diff(name, &then, &now, &mut out);
    assert!(out.is_empty(), "{name} differs from 74efdd5:\n{}", out.join("\n"));
}

/// TOML `base` with every key of `over` set over it ([`wair::scenario::overlay`]).
fn overlay(base: &str, over: &str) -> String {
    let mut a: toml::Table = base.parse().expect("base TOML");
    wair::scenario::overlay(&mut a, over.parse().expect("overlay TOML"));
    toml::to_string(&a).expect("merged TOML")
}

#[test]
fn truth_mode_reproduces_the_closed_loop_before_the_onboard_controller() {
    // the defaults of then: the single plane, alone and laid over the thrust-less recipe
    let single_plane = include_str!("../../configs/single-plane.toml");
    let plane = Scenario::from_toml(single_plane).unwrap();
    let recipe =
        Scenario::from_toml(&overlay(include_str!("../../configs/thrustless.toml"), single_plane)).unwrap();
    std::thread::scope(|s| {
        s.spawn(|| check("45deg", plane.clone(), S45));
        s.spawn(|| check("135deg", Scenario { slope_deg: 135.0, ..plane.clone() }, S135));
        s.spawn(|| check("thrustless-30deg", Scenario { slope_deg: 30.0, ..recipe.clone() }, TL30));
    });
}
