//! The Rapier plant driven through `wair-cli control` over pipes (`wair-cli drive`: the plant,
//! sensors and metrics in one process, the onboard controller and the MPC in another, newline-
//! delimited JSON between them) gives the summary of the in-process `simulate` of the same
//! scenario bit for bit: every number but the wall-clock timing fields, compared by `to_bits`.
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use wair::{RunHooks, Scenario};

const TIMING: [&str; 6] =
    ["mpc_ms_p50", "mpc_ms_p99", "mpc_ms_max", "mpc_init_ms", "wall_time_s", "real_time_factor"];

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("wair-pipe-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Leaves of `a` that differ from `b` (numbers by their bits), timing fields skipped.
fn diff(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: different keys");
            for (k, v) in x {
                if !TIMING.contains(&k.as_str()) {
                    diff(&format!("{path}.{k}"), v, &y[k], out);
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                diff(&format!("{path}[{i}]"), v, w, out);
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (p, q) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if p.to_bits() != q.to_bits() {
                out.push(format!("{path}: {p:e} in process, {q:e} through the pipe"));
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{path}: {a} in process, {b} through the pipe")),
    }
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// Runs `toml` in process and through the pipe; returns the pipe's summary after comparing.
fn same_summary(name: &str, toml: &str) -> Value {
    let dir = tmp(name);
    let config = dir.join("scenario.toml");
    std::fs::write(&config, toml).unwrap();
    let mut sc = Scenario::from_toml(toml).unwrap();
    sc.output.no_log = true;
    sc.output.summary = Some(dir.join("in-process.json"));
    wair::run(&sc, &RunHooks::default()).unwrap();
    let piped = dir.join("through-the-pipe.json");
    let out = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["drive", "--quiet", "--no-log", "--config"])
        .arg(&config)
        .arg("--summary")
        .arg(&piped)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (read(&dir.join("in-process.json")), read(&piped));
    let mut d = Vec::new();
    diff(name, &a, &b, &mut d);
    assert!(d.is_empty(), "{name}: the pipe changed {} numbers:\n{}", d.len(), d.join("\n"));
    b
}

/// The default 45° climb, to the end.
#[test]
fn default_climb_through_the_pipe_is_bit_identical() {
    let s = same_summary("default", "");
    assert_eq!(s["end"], "completed");
    assert!(s["mpc_ticks"].as_u64().unwrap() > 500, "{s}");
    assert!(s["velocity_rmse_mps"].as_f64().is_some(), "estimator errors scored: {s}");
}

/// The optional frame fields (IMU attitude, joint rates), another seed and slope, and the
/// no-delay timing.
#[test]
fn optional_channels_and_no_delay_through_the_pipe_are_bit_identical() {
    let base = "slope_deg = 20.0\nduration_s = 1.5\nseed = 5\n";
    same_summary("channels", &format!("{base}[sensors]\norientation = true\njoint_rates = true\n"));
    let s = same_summary("no-delay", &format!("{base}delay = false\n"));
    assert_eq!(s["end"], "time_cap");
}
