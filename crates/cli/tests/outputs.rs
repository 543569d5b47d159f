//! Output paths that are not plain files, from the command line (the path policy of `outfile`):
//! `-`, a FIFO, a symbolic link, a full device, a read-only directory, a closed pipe; and the
//! JSON outputs are finite or the command fails naming the input.
#![cfg(unix)]

use std::io::Write;
use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A short closed-loop run without a log.
const SHORT: [&str; 5] = ["simulate", "--quiet", "--duration", "0.2", "--no-log"];

fn wair(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wair-cli")).args(args).current_dir(dir).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wair-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn summary_json(bytes: &[u8]) -> serde_json::Value {
    let v: serde_json::Value = serde_json::from_slice(bytes).expect("the summary is JSON");
    assert!(v["sim_time_s"].as_f64().is_some_and(|t| t > 0.0), "{v}");
    v
}

#[test]
fn summary_to_stdout_moves_the_table_to_stderr() {
    let d = scratch("stdout");
    for path in ["-", "/dev/stdout"] {
        let o = wair(&[&SHORT[..], &["--summary", path]].concat(), &d);
        assert!(o.status.success(), "{path}: {}", stderr(&o));
        summary_json(&o.stdout);
        assert!(
            stderr(&o).contains("WAIR closed loop") && stderr(&o).contains("summary                stdout")
        );
    }
    // two outputs cannot share stdout
    let o = wair(&["simulate", "--log", "-", "--summary", "-"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--log and --summary"), "{}", stderr(&o));
    assert!(std::fs::read_dir(&d).unwrap().next().is_none(), "nothing is written beside");
}

#[test]
fn log_to_stdout_is_a_complete_mcap() {
    let d = scratch("log-stdout");
    let o = wair(&["simulate", "--quiet", "--duration", "0.3", "--log", "-", "--summary", "s.json"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.starts_with(b"\x89MCAP0\r\n"), "stdout is not MCAP");
    std::fs::write(d.join("copy.mcap"), &o.stdout).unwrap();
    let log = wairlog::read(d.join("copy.mcap")).unwrap();
    assert!(!log.truncated && log.run.is_some_and(|r| r.status == "completed"));
    assert!(log.grf.is_some_and(|g| !g.is_empty()));
    summary_json(&std::fs::read(d.join("s.json")).unwrap());
}

#[test]
fn summary_to_a_fifo_is_written_through_it() {
    let d = scratch("fifo");
    let fifo = d.join("summary.pipe");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let o = wair(&[&SHORT[..], &["--summary", fifo.to_str().unwrap()]].concat(), &d);
    assert!(o.status.success(), "{}", stderr(&o));
    summary_json(&reader.join().unwrap());
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO was replaced");
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "no temporary file beside the FIFO");
}

#[test]
fn summary_through_a_symlink_replaces_the_target_and_keeps_the_link() {
    let d = scratch("link");
    std::fs::create_dir(d.join("runs")).unwrap();
    std::fs::write(d.join("runs/latest.json"), "old").unwrap();
    std::os::unix::fs::symlink("runs/latest.json", d.join("summary.json")).unwrap();
    let o = wair(&[&SHORT[..], &["--summary", "summary.json"]].concat(), &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(d.join("summary.json")).unwrap().file_type().is_symlink());
    summary_json(&std::fs::read(d.join("runs/latest.json")).unwrap());
}

/// `/dev/full` (ENOSPC): exit code 1 naming the path, and the device node stays. As root the
/// test uses its own `/dev/full` node (`mknod c 1 7`), so that a regression cannot replace the
/// real one (the bug this guards against did, as root).
#[test]
fn a_full_device_is_exit_1_and_stays_a_device() {
    let d = scratch("full");
    let own = d.join("full");
    let made = Command::new("mknod")
        .args([own.as_os_str(), "c".as_ref(), "1".as_ref(), "7".as_ref()])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let dev = if made { own } else { PathBuf::from("/dev/full") };
    let o = wair(&[&SHORT[..], &["--summary", dev.to_str().unwrap()]].concat(), &d);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(dev.to_str().unwrap()) && stderr(&o).contains("No space left"),
        "{}",
        stderr(&o)
    );
    assert!(std::fs::symlink_metadata(&dev).unwrap().file_type().is_char_device());
}

/// A read-only directory (EACCES): exit code 1 naming the path, found before the run. Root
/// ignores a directory's mode, so as root the read-only directory is `/sys`.
#[test]
fn a_read_only_directory_is_exit_1_naming_the_path() {
    let d = scratch("ro");
    let ro = d.join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let dir =
        if std::fs::File::create(ro.join("probe")).is_err() { ro.clone() } else { PathBuf::from("/sys") };
    let target = dir.join("wair.summary.json");
    let o = wair(&["simulate", "--quiet", "--summary", target.to_str().unwrap()], &d);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(target.to_str().unwrap()), "{}", stderr(&o));
    assert!(stderr(&o).contains("Permission denied"), "{}", stderr(&o));
    // refused before the run: no log was started
    assert!(!d.join("wair-45deg.mcap.partial").exists() && !d.join("wair-45deg.mcap").exists());
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// A closed pipe (EPIPE) on stdout is an error naming stdout with exit code 1, not a panic.
#[test]
fn a_closed_pipe_is_exit_1() {
    // the read end is closed before the child starts, so that its first write fails (closing it
    // after the spawn would race the child's write into the pipe's buffer)
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["config", "--print-default"])
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("-: cannot write") && stderr(&o).contains("Broken pipe"), "{}", stderr(&o));
}

/// `model eval` with the issue's request (every state entry 1e308): exit 2 naming the inputs,
/// never `null` on stdout.
#[test]
fn model_eval_non_finite_is_exit_2_naming_the_input() {
    let x = vec!["1e308"; 42].join(",");
    let u = vec!["0"; 27].join(",");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["model", "eval"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let request = format!(r#"{{"slope_deg": 45, "x": [{x}], "u": [{u}]}}"#);
    child.stdin.take().unwrap().write_all(request.as_bytes()).unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
    assert!(stderr(&o).contains("caused by x[") && stderr(&o).contains("= 1e308"), "{}", stderr(&o));
}

/// Sweep tables and figures follow the same policy: a symlinked table and figure keep their
/// links; `-` is no directory.
#[test]
fn sweep_and_report_outputs_follow_the_policy() {
    let d = scratch("sweep");
    let out = d.join("sweep");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(d.join("table.csv"), "old").unwrap();
    std::os::unix::fs::symlink("../table.csv", out.join("sweep.csv")).unwrap();
    let o = wair(&["sweep", "--slopes", "0", "--duration", "0.3", "--jobs", "1", "--out", "sweep"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(out.join("sweep.csv")).unwrap().file_type().is_symlink());
    assert!(std::fs::read_to_string(d.join("table.csv")).unwrap().starts_with("slope_deg,"));
    let figs = d.join("figs");
    std::fs::create_dir(&figs).unwrap();
    std::fs::write(d.join("thrust.png"), "old").unwrap();
    std::os::unix::fs::symlink("../thrust.png", figs.join("thrust.png")).unwrap();
    let o = wair(&["report", "--from", "sweep", "--out", "figs"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(figs.join("thrust.png")).unwrap().file_type().is_symlink());
    assert!(std::fs::read(d.join("thrust.png")).unwrap().starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(figs.join("thrust.svg")).unwrap().contains("<svg"));
    for args in [["sweep", "--slopes", "0", "--out", "-"], ["report", "--from", "sweep", "--out", "-"]] {
        let o = wair(&args, &d);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("--out -: a directory is needed"), "{}", stderr(&o));
    }
}

/// `--stances`: one CSV row per stance of the summary, the largest slip the summary's; on stdout
/// it moves the table to stderr, together with the summary on stdout it is refused (exit 2), and
/// an unwritable path is refused before the run (exit 1, naming the path).
#[test]
fn stances_csv_has_every_stance_of_the_summary() {
    let d = scratch("stances");
    let o = wair(
        &[
            "simulate",
            "--quiet",
            "--duration",
            "1.0",
            "--no-log",
            "--summary",
            "s.json",
            "--stances",
            "st.csv",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary_json(&std::fs::read(d.join("s.json")).unwrap());
    let csv = std::fs::read_to_string(d.join("st.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"));
    let lines: Vec<&str> = lines.collect();
    // every column a number but `name`, and `control_lag_ms` (the last but one) empty for a
    // contact the controller never took as a stance
    let lag_col = col("control_lag_ms");
    assert_eq!(lag_col, header.len() - 2);
    let rows: Vec<Vec<f64>> = lines
        .iter()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| *i != col("name") && *i != lag_col)
                .map(|(_, v)| v.parse::<f64>().expect("a number"))
                .collect()
        })
        .collect();
    assert_eq!(rows.len() as u64, s["stances"].as_u64().unwrap());
    let mut lags: Vec<f64> = lines
        .iter()
        .filter_map(|l| {
            l.split(',').nth(lag_col).filter(|v| !v.is_empty()).map(|v| v.parse::<f64>().expect("a lag"))
        })
        .collect();
    // the stances' contact dropouts add up to the summary's
    let dropouts_col = col("dropouts");
    let dropouts: u64 =
        lines.iter().map(|l| l.split(',').nth(dropouts_col).unwrap().parse::<u64>().expect("a count")).sum();
    assert_eq!(dropouts, s["contact_dropouts"].as_u64().expect("contact_dropouts"));
    assert!(!lags.is_empty(), "no stance the controller took");
    let median = wair::summary::quantile(&mut lags, 0.5);
    let p50 = s["control_lag_ms_p50"].as_f64().expect("control_lag_ms_p50");
    // the CSV rounds to whole milliseconds
    assert!((median - p50).abs() <= 0.5 + 1e-9, "CSV median {median} ms, summary {p50} ms");
    // the columns after `name` shift by one in the parsed rows
    let slip = col("max_slip_mm") - 1;
    let worst = rows.iter().map(|r| r[slip]).fold(0.0, f64::max);
    let want = s["max_slip_m"].as_f64().unwrap() * 1e3;
    assert!((worst - want).abs() < 1e-3, "CSV {worst} mm, summary {want} mm");
    assert!(rows.iter().all(|r| r[col("leg")] < 4.0 && r[col("t_end_s") - 1] >= r[col("t_start_s") - 1]));

    let o = wair(&[&SHORT[..], &["--stances", "-"]].concat(), &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("leg,name,segment,"));
    assert!(stderr(&o).contains("max slip"), "the table is not on stderr: {}", stderr(&o));

    let o = wair(&[&SHORT[..], &["--stances", "-", "--summary", "-"]].concat(), &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--stances"), "{}", stderr(&o));

    // a sweep writes one beside each run's summary when the config asks for one
    std::fs::write(d.join("st.toml"), "[output]\nstances = \"one.csv\"\n").unwrap();
    let o = wair(
        &["sweep", "--config", "st.toml", "--slopes", "0,10", "--duration", "0.3", "--jobs", "1", "--no-log"],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for slope in [0, 10] {
        let csv = std::fs::read_to_string(d.join("sweep").join(format!("wair-{slope}deg.stances.csv")));
        assert!(csv.is_ok_and(|c| c.starts_with("leg,name,")), "{slope}°: no per-run CSV");
    }
    assert!(!d.join("one.csv").exists());

    let target = d.join("missing-dir").join("st.csv");
    let o = wair(&[&SHORT[..], &["--stances", target.to_str().unwrap()]].concat(), &d);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("stances") && stderr(&o).contains("missing-dir"), "{}", stderr(&o));
}
