//! Bad input from the command line speaks: negative numbers reach the range checks, TOML type and
//! overflow errors name the file, the field and the line, and every size bound is stated at its
//! bound and above it. Exit code 2 throughout.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wair(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wair-cli")).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit code 2 and a message holding every one of `says`.
fn refused(args: &[&str], says: &[&str]) {
    let o = wair(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    for s in says {
        assert!(stderr(&o).contains(s), "{args:?}: expected {s:?} in: {}", stderr(&o));
    }
}

fn toml_file(name: &str, text: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-input-checks-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn negative_numbers_reach_the_range_check() {
    refused(&["simulate", "--slope", "-30"], &["slope_deg = -30 is outside [0, 180]"]);
    refused(&["simulate", "--speed", "-1"], &["speed_mps = -1 is outside [0, 1]"]);
    refused(&["simulate", "--mu", "-1"], &["mu = -1 is outside (0, 10]"]);
    refused(&["simulate", "--lean", "-0.5"], &["lean = -0.5 is outside [0, 1]"]);
    refused(&["simulate", "--seed", "-1"], &["--seed", "-1 is outside [0, 9223372036854775807]"]);
    refused(&["simulate", "--mpc-rate", "-50"], &["mpc_rate_hz = -50"]);
    refused(&["simulate", "--live", "--live-rate", "-1"], &["--live-rate -1"]);
    refused(&["sweep", "--slopes", "-10,20"], &["slope_deg = -10 is outside [0, 180]"]);
    refused(&["sweep", "--jobs", "-2"], &["--jobs", "-2 is outside [1, 64]"]);
    refused(&["plan", "--slope", "-5"], &["--slope -5 is outside [0, 180]"]);
    refused(&["plan", "--knots", "-3"], &["--knots", "-3 is outside [1, 64]"]);
    refused(&["plan", "--mu", "-0.7"], &["mu", "-0.7"]);
    refused(&["report", "--from", ".", "--snapshots", "-1"], &["--snapshots", "-1 is outside [1, 12]"]);
    refused(&["report", "--from", ".", "--window", "-2"], &["--window", "-2 is outside (0, 1e6] s"]);
    refused(&["sweep", "--shard", "-1/4"], &["--shard \"-1/4\"", "0 <= i < n"]);
    refused(&["simulate", "--distance", "-1"], &["distance_m = -1 is outside (0, 100]"]);
    refused(&["simulate", "--duration", "-1"], &["duration_s = -1 is outside (0, 600]"]);
    refused(&["drive", "--slope", "-30"], &["slope_deg = -30 is outside [0, 180]"]);
    refused(&["drive", "--duration", "-1"], &["duration_s = -1 is outside (0, 600]"]);
    // a leading '-' reaches the terrain's own check (a downhill first segment is a terrain)
    refused(&["simulate", "--terrain", "-10:abc"], &["--terrain segment 0 length_m `abc`"]);
    refused(&["simulate", "--terrain", "0:0.5,175:1"], &["terrain", "`angle_deg` = 175"]);
}

/// A terrain written out with no segment is refused (leaving it out is the single slope).
#[test]
fn an_empty_terrain_is_refused() {
    refused(&["simulate", "--terrain", ""], &["--terrain: no segment"]);
    let p = toml_file("empty-terrain.toml", "[terrain]\nsegments = []\n");
    refused(&["simulate", "--config", s(&p)], &["`terrain.segments`", "no segment"]);
}

#[test]
fn toml_type_and_overflow_errors_name_file_field_and_line() {
    let cases = [
        (
            "seed.toml",
            "slope_deg = 30.0\nseed = 18446744073709551615\n",
            ":2:8: `seed`",
            "9223372036854775807",
        ),
        ("type.toml", "[mpc.problem]\nknots = \"many\"\n", ":2:9: `mpc.problem.knots`", "invalid type"),
        ("neg.toml", "\n[mpc.scp]\nqp_max_iter = -1\n", ":3:15: `mpc.scp.qp_max_iter`", "[0, 4294967295]"),
        ("big.toml", "duration_s = 1e999\n", ":1:", "duration_s"),
    ];
    for (name, text, at, says) in cases {
        let p = toml_file(name, text);
        for cmd in [
            &["simulate", "--config", s(&p)][..],
            &["config", "--check", s(&p)],
            &["control", "--config", s(&p)],
        ] {
            refused(cmd, &[&format!("{}{at}", s(&p)), says]);
        }
    }
}

/// `wair-cli control` refuses the modes that need the plant's state, as bad input.
#[test]
fn control_refuses_an_estimator_without_sensors() {
    let p = toml_file("truth.toml", "estimator = \"truth\"\n");
    refused(&["control", "--config", s(&p)], &["estimator = \"truth\" needs the plant's state"]);
}

/// `--estimator` picks what the controller knows (the summary says which ran); an unknown name
/// is refused, listing the valid ones.
#[test]
fn estimator_flag_selects_the_mode() {
    let d = toml_file("x", "").parent().unwrap().to_path_buf();
    for mode in ["truth", "kf"] {
        let summary = d.join(format!("est-{mode}.summary.json"));
        let o = wair(&[
            "simulate",
            "--quiet",
            "--no-log",
            "--distance",
            "0.02",
            "--estimator",
            mode,
            "--summary",
            s(&summary),
        ]);
        assert!(o.status.success(), "--estimator {mode}: {}", stderr(&o));
        let text = std::fs::read_to_string(&summary).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["estimator"], mode);
        assert_eq!(v["velocity_rmse_mps"].is_null(), mode == "truth", "{mode}: {}", v["velocity_rmse_mps"]);
    }
    refused(&["simulate", "--estimator", "oracle"], &["oracle", "kf", "truth", "shadow"]);
}

#[test]
fn sizes_are_refused_above_their_bound_and_accepted_at_it() {
    // the horizon: a torso plan at 129 knots runs; 130 and more are refused with the bound
    let o = wair(&["plan", "--knots", "64", "--cycles", "2", "--formulation", "torso", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    refused(&["plan", "--knots", "64", "--cycles", "3"], &["193 knots is above 129"]);
    refused(&["plan", "--knots", "65"], &["--knots", "65 is outside [1, 64]"]);
    let at = toml_file("at.toml", "[mpc.problem]\nknots = 129\nintervals_per_period = 64\n");
    let o = wair(&["config", "--check", s(&at)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let above = toml_file("above.toml", "[mpc.problem]\nknots = 100000\n");
    refused(&["simulate", "--config", s(&above)], &["mpc.problem", "`knots`: 100000 is above 129"]);
    let above = toml_file("above-ipp.toml", "[mpc.problem]\nintervals_per_period = 128\n");
    refused(&["config", "--check", s(&above)], &["`intervals_per_period`: 128 is above 64"]);
    let full = toml_file(
        "full.toml",
        "[mpc.problem]\nformulation = \"full\"\nknots = 129\nintervals_per_period = 16\n",
    );
    refused(&["config", "--check", s(&full)], &["knots × intervals_per_period", "2064 is above 1056"]);
    let caps = toml_file("caps2.toml", "[mpc]\ncold_start_iterations = 101\n[mpc.scp]\nqp_max_iter = 100\n");
    refused(&["config", "--check", s(&caps)], &["`cold_start_iterations`: 101 is above 100"]);
    let caps = toml_file("caps3.toml", "[mpc.scp]\nmax_iterations = 100\nqp_max_iter = 101\n");
    refused(&["config", "--check", s(&caps)], &["`scp.qp_max_iter`: 101 is above 100"]);
    // the batch: slopes and jobs
    let slopes: Vec<String> = (0..182).map(|i| format!("{}", i as f64 * 0.5)).collect();
    refused(&["sweep", "--slopes", &slopes.join(",")], &["--slopes: 182 slopes is above 181"]);
    refused(&["sweep", "--slopes", "10,20,10"], &["--slopes: 10 is listed twice"]);
    refused(&["sweep", "--jobs", "65"], &["65 is outside [1, 64]"]);
    // at the bounds: 181 slopes and 64 jobs are accepted (one shard of them runs: slope 0)
    let slopes: Vec<String> = (0..181).map(|i| i.to_string()).collect();
    let out = std::env::temp_dir().join(format!("wair-input-checks-{}/sweep-at-bound", std::process::id()));
    let args =
        ["sweep", "--slopes", &slopes.join(","), "--shard", "0/181", "--jobs", "64", "--duration", "0.2"];
    let o = wair(&[&args[..], &["--out", s(&out)]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("sweep-shard0of181.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "a header and the one slope of the shard: {csv}");
}

#[test]
fn print_default_states_the_bounds() {
    let o = wair(&["config", "--print-default"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for says in [
        "knots = 9  # 2 to 129",
        "intervals_per_period = 8  # 1 to 64",
        "max_iterations = 1  # 1 to 100",
        "qp_max_iter = 30  # 1 to 100",
        "cold_start_iterations = 30  # 1 to 100",
        "duration_s = 25.0  # range (0, 600]",
        "seed = 0  # 0 to 9223372036854775807",
        "# segments = [[0.0, 0.6], [45.0, 3.0]]  # [[angle_deg, length_m], …], at most 64 segments",
        "sweep --slopes takes at most 181 slopes",
    ] {
        assert!(text.contains(says), "{says:?} not in\n{text}");
    }
}
