//! `wair-cli campaign`: sharded in 4 and merged equals the unsharded table byte for byte; a
//! campaign killed (SIGKILL) or interrupted (SIGINT) mid-way leaves only valid JSON and, rerun,
//! gives the same table; `campaign compare` pairs the two variants run for run; bad specs fail
//! with exit code 2 naming the field.
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// 2 cases × 2 variants × 3 seeds of a 0.4 s run at 45°: 12 runs of ≈ 0.2 s each.
const SPEC: &str = r#"
name = "test"
[base]
duration_s = 0.4
distance_m = 0.03
[cases.nominal]
[cases.push]
disturbances.pushes = [{ impulse_ns = 2.0, direction = "lateral", t_s = 0.1 }]
disturbances.push_jitter = { time_s = 0.05, direction_deg = 20.0 }
[variants.off]
adaptation = { friction = { enabled = false }, thrust_fault = false }
[variants.on]
[[grid]]
slopes = [45.0]
seeds = 3
cases = ["nominal", "push"]
"#;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wair-cli"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-campaign-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(o: Output) -> Output {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn campaign(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut c = bin();
    c.args(["campaign", "--quiet", "--jobs", "2", "--spec"]).arg(spec).arg("--out").arg(out).args(extra);
    c.output().unwrap()
}

fn spawn(spec: &Path, out: &Path) -> Child {
    bin()
        .args(["campaign", "--quiet", "--jobs", "1", "--spec"])
        .arg(spec)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn merge(dirs: &[&Path], table: &Path) -> [Vec<u8>; 3] {
    let mut c = bin();
    c.args(["campaign", "merge"]).args(dirs).arg("--out").arg(table);
    ok(c.output().unwrap());
    ["csv", "json", "md"].map(|e| std::fs::read(table.with_extension(e)).unwrap())
}

fn records(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir.join("runs"))
        .map(|rd| {
            rd.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "json")).collect()
        })
        .unwrap_or_default()
}

/// Every `.json` under `runs/` and `work/` parses (partial files have another name).
fn all_json_valid(dir: &Path) -> usize {
    let mut n = 0;
    for sub in ["runs", "work"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap().flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "json") {
                let text = std::fs::read_to_string(&p).unwrap();
                serde_json::from_str::<serde_json::Value>(&text)
                    .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                n += 1;
            }
        }
    }
    n
}

/// Starts a campaign, waits for its first record, stops it with `signal`, checks what it left.
fn stop_midway(spec: &Path, out: &Path, signal: &str) {
    let mut child = spawn(spec, out);
    let start = Instant::now();
    while records(out).is_empty() && start.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    assert!(!status.success(), "a stopped campaign must not exit 0");
    let done = records(out).len();
    assert!((1..12).contains(&done), "{signal}: {done} of 12 runs done when stopped");
    assert!(all_json_valid(out) >= done);
}

#[test]
fn sharded_interrupted_and_resumed_campaigns_give_the_same_table() {
    let root = tmp("main");
    let spec = root.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();

    // unsharded, in one go
    let whole = root.join("whole");
    let out = ok(campaign(&spec, &whole, &[]));
    assert!(String::from_utf8_lossy(&out.stdout).contains("| 45° | push | on | 3 |"));
    assert_eq!(records(&whole).len(), 12);
    let want = merge(&[&whole], &root.join("whole-table"));
    // the campaign's own table is the merged one
    assert_eq!(std::fs::read(whole.join("table.md")).unwrap(), want[2]);

    // four shards into one directory, then merged; and into four directories
    let shared = root.join("shared");
    let mut dirs = Vec::new();
    for i in 0..4 {
        ok(campaign(&spec, &shared, &["--shard", &format!("{i}/4")]));
        let d = root.join(format!("shard{i}"));
        ok(campaign(&spec, &d, &["--shard", &format!("{i}/4")]));
        assert_eq!(records(&d).len(), 3);
        dirs.push(d);
    }
    assert_eq!(merge(&[&shared], &root.join("shared-table")), want, "sharded into one directory");
    let refs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    assert_eq!(merge(&refs, &root.join("sharded-table")), want, "sharded into four directories");

    // killed mid-campaign, rerun: the same table; a rerun of a finished campaign runs nothing
    for (signal, name) in [("-KILL", "killed"), ("-INT", "interrupted")] {
        let d = root.join(name);
        stop_midway(&spec, &d, signal);
        let out = ok(campaign(&spec, &d, &[]));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains(" 0 done before"), "{name}: the rerun skipped nothing: {err}");
        assert_eq!(merge(&[&d], &root.join(format!("{name}-table"))), want, "{name}");
    }
    let out = ok(campaign(&spec, &whole, &[]));
    assert!(String::from_utf8_lossy(&out.stderr).contains("12 done before, 0 to run"));
    compare_the_two_variants(&root, &whole, &dirs);

    // the table: Wilson interval of 3 of 3 successes is [43.8 %, 100 %]
    let table: serde_json::Value = serde_json::from_slice(&want[1]).unwrap();
    let cells = table["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    for c in cells {
        assert_eq!(c["runs"], 3);
        let k = c["successes"].as_u64().unwrap();
        assert!(k <= 3);
        if k == 3 {
            assert!((c["ci_low"].as_f64().unwrap() - 0.4385).abs() < 1e-3, "{c}");
        }
    }
    let _ = std::fs::remove_dir_all(&root);
}

fn compare_cmd(a: &[&Path], a_variant: Option<&str>, b: &[&Path], b_variant: Option<&str>) -> Command {
    let mut c = bin();
    c.args(["campaign", "compare", "--a"]).args(a).arg("--b").args(b);
    if let Some(v) = a_variant {
        c.args(["--a-variant", v]);
    }
    if let Some(v) = b_variant {
        c.args(["--b-variant", v]);
    }
    c
}

/// `campaign compare`: the variants of one campaign run for run, its shards as one side, the
/// counts those of the merged table, and the errors of a side that is not one variant.
fn compare_the_two_variants(root: &Path, whole: &Path, shards: &[PathBuf]) {
    let stem = root.join("cmp");
    let out = ok(compare_cmd(&[whole], Some("off"), &[whole], Some("on"))
        .arg("--out")
        .arg(&stem)
        .output()
        .unwrap());
    let md = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(md.contains("6 pairs (same slope, case and seed), unpaired: 0 of A, 0 of B"), "{md}");
    assert_eq!(
        std::fs::read_to_string(stem.with_extension("md")).unwrap(),
        &md[..md.rfind("comparison: ").unwrap()]
    );
    let cmp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stem.with_extension("json")).unwrap()).unwrap();
    let rows = cmp["rows"].as_array().unwrap();
    assert_eq!(rows.iter().map(|r| r["case"].as_str().unwrap()).collect::<Vec<_>>(), ["nominal", "push"]);
    // each side's successes are the merged table's of its cell
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("table.json")).unwrap()).unwrap();
    for r in rows {
        assert_eq!(r["pairs"], 3);
        for (side, variant) in [("a", "off"), ("b", "on")] {
            let cell = table["cells"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["case"] == r["case"] && c["variant"] == variant)
                .unwrap();
            assert_eq!(r["success"][side], cell["successes"], "{r}");
            assert_eq!(r["within_slip_target"][side], cell["within_slip_target"], "{r}");
            assert_eq!(r["chattering"][side], cell["runs_with_chatter"], "{r}");
        }
        let p = r["success"]["p"].as_f64().unwrap();
        assert!(p > 0.0 && p <= 1.0);
        // the discordant pairs, counted from the run records themselves
        let case = r["case"].as_str().unwrap();
        let outcome = |variant: &str, seed: u64| {
            let rec: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(whole.join(format!("runs/45deg-{case}-{variant}-s{seed:03}.json")))
                    .unwrap(),
            )
            .unwrap();
            let success = rec["success"].as_bool().unwrap();
            (success, success && rec["summary"]["max_slip_m"].as_f64().unwrap() <= 0.01)
        };
        let (mut only_a, mut only_b) = ([0u64; 2], [0u64; 2]);
        for seed in 0..3 {
            let (a, b) = (outcome("off", seed), outcome("on", seed));
            for (i, (x, y)) in [(a.0, b.0), (a.1, b.1)].into_iter().enumerate() {
                only_a[i] += u64::from(x && !y);
                only_b[i] += u64::from(y && !x);
            }
        }
        for (i, outcome) in ["success", "within_slip_target"].into_iter().enumerate() {
            assert_eq!(
                (&r[outcome]["only_a"], &r[outcome]["only_b"]),
                (&only_a[i].into(), &only_b[i].into()),
                "{r}"
            );
        }
    }
    // a variant against itself, its shards as side B: no discordant pair, no slip difference
    let refs: Vec<&Path> = shards.iter().map(PathBuf::as_path).collect();
    let same = root.join("same");
    ok(compare_cmd(&[whole], Some("on"), &refs, Some("on")).arg("--out").arg(&same).output().unwrap());
    let cmp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(same.with_extension("json")).unwrap()).unwrap();
    assert_eq!(cmp["total"]["pairs"], 6);
    for r in cmp["rows"].as_array().unwrap().iter().chain([&cmp["total"]]) {
        for outcome in ["success", "within_slip_target"] {
            let o = &r[outcome];
            assert_eq!(
                (&o["only_a"], &o["only_b"], o["p"].as_f64()),
                (&0.into(), &0.into(), Some(1.0)),
                "{r}"
            );
            assert_eq!(o["a"], o["b"], "{r}");
        }
        if r["both_succeeded"].as_u64().unwrap() > 0 {
            assert_eq!(
                (r["slip_diff_median_mm"].as_f64(), &r["b_slips_less"]),
                (Some(0.0), &0.into()),
                "{r}"
            );
        }
    }
    // records another build wrote (every scenario hash differs from this build's): stale, so
    // side B has no run — unless taken as written (`--as-recorded`), when they pair as before
    let other = root.join("other-build");
    std::fs::create_dir_all(other.join("runs")).unwrap();
    std::fs::copy(whole.join("spec.toml"), other.join("spec.toml")).unwrap();
    for path in records(whole) {
        let mut rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        rec["scenario_hash"] = "another-build".into();
        std::fs::write(other.join("runs").join(path.file_name().unwrap()), rec.to_string()).unwrap();
    }
    let o = compare_cmd(&[whole], Some("off"), &[&other], Some("on")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("12 records are stale") && err.contains("--as-recorded"), "{err}");
    let as_written = root.join("as-written");
    let out = ok(compare_cmd(&[whole], Some("off"), &[&other], Some("on"))
        .arg("--as-recorded")
        .arg("--out")
        .arg(&as_written)
        .output()
        .unwrap());
    let md = String::from_utf8_lossy(&out.stdout);
    assert!(md.contains("(variant on, records as written)") && md.contains("6 pairs"), "{md}");
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(stem.with_extension("json")).unwrap()).unwrap();
    let b: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(as_written.with_extension("json")).unwrap()).unwrap();
    assert_eq!(a["rows"], b["rows"], "the same records pair the same way");
    // taken as written, a record of a same-named case that walked another terrain (another
    // spec's case) is refused, naming the case and seed
    let path = other.join("runs/45deg-nominal-on-s001.json");
    let mut rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    rec["summary"]["terrain"] = serde_json::json!([[0.0, 0.6], [45.0, 3.0]]);
    std::fs::write(&path, rec.to_string()).unwrap();
    let o = compare_cmd(&[whole], Some("off"), &[&other], Some("on")).arg("--as-recorded").output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("case \"nominal\" at 45°, seed 1") && err.contains("do not pair"), "{err}");
    // errors: two variants and none chosen, a variant that is not there, not a campaign
    for (cmd, want) in [
        (
            compare_cmd(&[whole], None, &[whole], Some("on")),
            "holds the variants off, on: choose one (--a-variant)",
        ),
        (compare_cmd(&[whole], Some("off"), &[whole], Some("of")), "no run of variant \"of\""),
        (compare_cmd(&[&root.join("nowhere")], None, &[whole], Some("on")), "spec.toml"),
    ] {
        let mut cmd = cmd;
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{want}: {err}");
        assert!(err.contains(want), "expected {want:?} in: {err}");
    }
}

#[test]
fn bad_specs_fail_naming_the_field() {
    let root = tmp("bad");
    let cases = [
        (
            SPEC.replace("cases = [\"nominal\", \"push\"]", "cases = [\"nominal\", \"shove\"]"),
            "unknown case \"shove\"",
        ),
        ("name = \"empty\"\n[cases.nominal]\n".to_string(), "grid is empty"),
        (SPEC.replace("impulse_ns = 2.0", "impulse_ns = -2.0"), "disturbances.pushes[0].impulse_ns"),
        (
            SPEC.replace("[cases.nominal]", "[cases.nominal]\ndisturbances.thrust = { capacity = 1.25 }"),
            "disturbances.thrust.capacity",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let spec = root.join(format!("bad{i}.toml"));
        std::fs::write(&spec, text).unwrap();
        let o = campaign(&spec, &root.join(format!("out{i}")), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{want}: {err}");
        assert!(err.contains(want), "expected {want:?} in: {err}");
    }
    let o = bin()
        .args(["campaign", "merge"])
        .arg(root.join("nowhere"))
        .arg("--out")
        .arg(root.join("t"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("spec.toml"));
    let _ = std::fs::remove_dir_all(&root);
}
