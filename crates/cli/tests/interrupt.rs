//! Ctrl-C during `wair-cli simulate`: the run stops, the MCAP log is finished (footer, status
//! `interrupted`) under its final name, the summary says so, and the exit code is non-zero.
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn ctrl_c_finishes_the_log() {
    let dir = std::env::temp_dir().join(format!("wair-int-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_wair-cli"))
        .args(["simulate", "--quiet", "--slope", "20", "--duration", "60"])
        .current_dir(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Let it get going (past the initialisation solve), then interrupt.
    let partial = dir.join("wair-20deg.mcap.partial");
    let start = Instant::now();
    while !partial.exists() && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert!(!out.status.success(), "an interrupted run must not exit 0");
    let log = dir.join("wair-20deg.mcap");
    assert!(log.exists(), "log not finished: {}", String::from_utf8_lossy(&out.stderr));
    assert!(!partial.exists());
    let read = wairlog::read(&log).unwrap();
    let run = read.run.expect("wair.run metadata");
    assert_eq!(run.status, "interrupted");
    assert!(!read.truncated);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("wair-20deg.summary.json")).unwrap()).unwrap();
    assert_eq!(summary["end"], "interrupted");
    assert!(summary["sim_time_s"].as_f64().unwrap() < 60.0);
}
