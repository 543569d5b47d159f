//! Generated scenario files against `wair-cli`: proptest picks one to three fields of the scenario
//! (every leaf of the default, the optional output fields and misspelt ones) and gives each a
//! hostile value — NaN, ±∞, huge, negative, a wrong type, a wrong-length array, an overflowing
//! integer — or a plausible one. Every file must be either accepted by `config --check` (and
//! then run by a short `simulate` to exit code 0; at most [`RUNS`] such runs) or refused with exit
//! code 2 and a message naming a field. No panic, no exit code 1, no process past [`WATCHDOG`].
//!
//! The seed is fixed, so CI runs the same files every time; to explore, set
//! `PROPTEST_RNG_SEED` (any u64), `PROPTEST_CASES` and `WAIR_FUZZ_RUNS`.
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::LazyLock;
use std::time::{Duration, Instant};

/// Generated files (`config --check` each: ≈ 5 ms).
const CASES: u32 = 300;
/// Accepted files also run for real (`simulate --duration 0.2`: ≈ 0.1–3 s each), at most this
/// many (`WAIR_FUZZ_RUNS` overrides).
const RUNS: usize = 24;
/// CI's seed.
const SEED: u64 = 19;
/// No process may take longer (a hang is a failure, not a wait).
const WATCHDOG: Duration = Duration::from_secs(120);

/// Every field of the scenario, dotted, with its default: the default's leaves, the optional
/// output paths and rates, and two misspelt names (defaults a string and a number).
static FIELDS: LazyLock<Vec<(String, toml::Value)>> = LazyLock::new(|| {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(sub) => walk(&path, sub, out),
                _ => out.push((path, v.clone())),
            }
        }
    }
    let table: toml::Table = wair::Scenario::default_toml().parse().expect("the default parses");
    let mut out = Vec::new();
    walk("", &table, &mut out);
    let s = |v: &str| toml::Value::String(v.into());
    for (extra, v) in [
        ("output.mcap", s("fuzz.mcap")),
        ("output.summary", s("fuzz.json")),
        ("output.scene_hz", toml::Value::Float(25.0)),
        ("output.series_hz", toml::Value::Float(250.0)),
        ("slope_dge", toml::Value::Float(30.0)),
        ("mpc.problem.knotz", toml::Value::Integer(9)),
    ] {
        out.push((extra.to_owned(), v));
    }
    out
});

/// A generated value: TOML text, or the field's default scaled by a factor (plausible values,
/// so that some files are valid and run).
#[derive(Debug, Clone)]
enum Gen {
    Text(String),
    Scaled(f64),
}

/// `v` scaled by `f`: numbers (and arrays of them) multiplied, booleans flipped for f < 1.
fn scaled(v: &toml::Value, f: f64) -> toml::Value {
    match v {
        toml::Value::Float(x) => toml::Value::Float(x * f),
        toml::Value::Integer(i) => toml::Value::Integer((*i as f64 * f).round() as i64),
        toml::Value::Boolean(b) => toml::Value::Boolean(if f < 1.0 { !b } else { *b }),
        toml::Value::Array(a) => toml::Value::Array(a.iter().map(|x| scaled(x, f)).collect()),
        other => other.clone(),
    }
}

/// The file: one dotted key per edit.
fn document(edits: &[(usize, Gen)]) -> String {
    edits
        .iter()
        .map(|(i, g)| {
            let (field, default) = &FIELDS[*i];
            let value = match g {
                Gen::Text(t) => t.clone(),
                Gen::Scaled(f) => scaled(default, *f).to_string(),
            };
            format!("{field} = {value}\n")
        })
        .collect()
}

static RAN: AtomicUsize = AtomicUsize::new(0);

/// A hostile value as TOML text, or a plausible one.
fn value() -> impl Strategy<Value = Gen> {
    let plausible =
        prop_oneof![Just(0.0), Just(0.5), Just(0.9), Just(1.0), Just(1.1), Just(2.0), 0.0f64..3.0];
    prop_oneof![5 => hostile().prop_map(Gen::Text), 3 => plausible.prop_map(Gen::Scaled)]
}

/// A hostile value as TOML text.
fn hostile() -> impl Strategy<Value = String> {
    let float = prop_oneof![
        Just("nan".to_owned()),
        Just("inf".to_owned()),
        Just("-inf".to_owned()),
        Just("1e308".to_owned()),
        Just("-1e308".to_owned()),
        Just("1e999".to_owned()),
        Just("-0.0".to_owned()),
        Just("5e-324".to_owned()),
        (-1e6f64..1e6).prop_map(|v| format!("{v:?}")),
        (0.0f64..2.0).prop_map(|v| format!("{v:?}")),
    ];
    let int = prop_oneof![
        Just("-1".to_owned()),
        Just("0".to_owned()),
        Just("1".to_owned()),
        Just("9223372036854775807".to_owned()),
        Just("18446744073709551615".to_owned()),
        Just("18446744073709551616".to_owned()),
        Just("340282366920938463463374607431768211457".to_owned()),
        (-1000i64..100_000).prop_map(|v| v.to_string()),
    ];
    let other = prop_oneof![
        Just("\"x\"".to_owned()),
        Just("\"\"".to_owned()),
        Just("true".to_owned()),
        Just("false".to_owned()),
        Just("[]".to_owned()),
        Just("[1.0, 2.0]".to_owned()),
        Just("[nan, 0.0, 0.3]".to_owned()),
        Just("[0.1, 0.0, 0.3]".to_owned()),
        Just("[0.5, 0.5, 0.5, 0.5]".to_owned()),
        Just("{ a = 1 }".to_owned()),
        Just("1979-05-27T07:32:00Z".to_owned()),
        Just("\"torso\"".to_owned()),
        Just("\"walking_trot\"".to_owned()),
    ];
    prop_oneof![3 => float, 3 => int, 2 => other]
}

/// One to three `(field, value)` edits, written as dotted keys (no table headers, so two edits
/// in one table are still one valid document).
fn edits() -> impl Strategy<Value = Vec<(usize, Gen)>> {
    prop::collection::vec((0..FIELDS.len(), value()), 1..=3)
}

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `wair-cli args` in `dir`, killed past the watchdog.
fn wair(args: &[&str], dir: &Path) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > WATCHDOG {
            let _ = child.kill();
            panic!("wair-cli {args:?} ran past {WATCHDOG:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().unwrap()
}

/// Whether `msg` names a field of the scenario: `` `f`` ``, `f =`, `f is` or `f (` for a dotted
/// field or a dotted suffix of one.
fn names_a_field(msg: &str) -> bool {
    FIELDS.iter().any(|(f, _)| {
        let parts: Vec<&str> = f.split('.').collect();
        (0..parts.len()).any(|i| {
            let name = parts[i..].join(".");
            [format!("`{name}"), format!("{name} ="), format!("{name} is"), format!("{name} (")]
                .iter()
                .any(|p| msg.contains(p.as_str()))
        })
    })
}

fn runs() -> usize {
    std::env::var("WAIR_FUZZ_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(RUNS)
}

/// [`CASES`] cases from [`SEED`], unless the environment says otherwise.
fn config() -> ProptestConfig {
    let env = ProptestConfig::default();
    ProptestConfig {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() { env.cases } else { CASES },
        rng_seed: if std::env::var_os("PROPTEST_RNG_SEED").is_some() {
            env.rng_seed
        } else {
            proptest::test_runner::RngSeed::Fixed(SEED)
        },
        failure_persistence: None,
        ..env
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn generated_configs_run_or_name_a_field(edits in edits()) {
        let dir = scratch();
        let text = document(&edits);
        let file = dir.join(format!("case-{}.toml", std::process::id()));
        std::fs::write(&file, &text).unwrap();
        let file_s = file.to_str().unwrap();
        let check = wair(&["config", "--check", file_s], &dir);
        let err = String::from_utf8_lossy(&check.stderr).into_owned();
        match check.status.code() {
            Some(0) => {
                if RAN.fetch_add(1, Ordering::Relaxed) < runs() {
                    let summary = dir.join("fuzz.summary.json");
                    let args = ["simulate", "--quiet", "--no-log", "--duration", "0.2", "--config", file_s,
                        "--summary", summary.to_str().unwrap()];
                    let run = wair(&args, &dir);
                    let err = String::from_utf8_lossy(&run.stderr);
                    match run.status.code() {
                        Some(0) => {}
                        Some(2) => prop_assert!(names_a_field(&err), "{text}\nexit 2 naming no field: {err}"),
                        code => prop_assert!(false, "{text}\naccepted, then simulate exited {code:?}: {err}"),
                    }
                }
            }
            Some(2) => prop_assert!(names_a_field(&err), "{text}\nexit 2 naming no field: {err}"),
            code => prop_assert!(false, "{text}\nconfig --check exited {code:?}: {err}"),
        }
    }
}

/// The generator is not all refusals: enough of its files are valid scenarios that the real
/// runs happen (counted in-process, `Scenario::from_toml` + `validate`).
#[test]
fn some_generated_configs_run() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig { cases: 1, ..config() });
    let accepted = (0..200)
        .filter(|_| {
            let edits = edits().new_tree(&mut runner).unwrap().current();
            let text = document(&edits);
            wair::Scenario::from_toml(&text).and_then(|s| s.validate()).is_ok()
        })
        .count();
    eprintln!("{accepted} of 200 generated files are valid scenarios");
    assert!(accepted >= 20, "only {accepted} of 200 generated files are valid scenarios");
}
