//! Logs to paths that are not plain files (the path policy of `outfile`): a FIFO gets a complete,
//! indexed MCAP streamed without seeking; a symbolic link keeps pointing at the finished log.
#![cfg(unix)]

use std::os::unix::fs::FileTypeExt;
use std::path::PathBuf;
use wairlog::{JointSample, LogWriter, RunEnd, ThrustSample};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wairlog-streams-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 4 s of joints and thrust at 1 kHz: several MB uncompressed, so several chunks.
fn write_run(w: &mut LogWriter) -> u64 {
    let n = 4000;
    for k in 0..n {
        let ns = k * 1_000_000;
        w.write(ns, &JointSample::new([1e-3 * k as f64; 12], [0.5; 12], [1.5; 12])).unwrap();
        w.write(ns, &ThrustSample::new([-30.0, 0.0, 10.0], 62.0)).unwrap();
    }
    n
}

#[test]
fn a_log_streams_through_a_fifo_complete_and_indexed() {
    let dir = tmpdir("fifo");
    let fifo = dir.join("live.mcap");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    let mut w = LogWriter::create(&fifo).unwrap();
    assert_eq!(w.partial_path(), fifo.as_path(), "a stream has no partial file");
    w.set_config(r#"{"slope_deg":45.0}"#);
    let n = write_run(&mut w);
    assert_eq!(w.finish(RunEnd::Completed).unwrap(), fifo);
    let bytes = reader.join().unwrap();
    assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo(), "the FIFO was replaced");
    assert!(!wairlog::writer::partial_path(&fifo).exists());
    // what came through the pipe is a finished log: summary section, chunk indexes, footer
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    assert!(summary.chunk_indexes.len() > 1, "{} chunks", summary.chunk_indexes.len());
    let copy = dir.join("copy.mcap");
    std::fs::write(&copy, &bytes).unwrap();
    let log = wairlog::read(&copy).unwrap();
    assert!(!log.truncated);
    assert_eq!(log.joints.unwrap().len() as u64, n);
    assert_eq!(log.thrust.unwrap().len() as u64, n);
    assert_eq!(log.run.unwrap().end, Some(RunEnd::Completed));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_log_through_a_symlink_replaces_its_target_and_keeps_the_link() {
    let dir = tmpdir("link");
    std::fs::create_dir(dir.join("runs")).unwrap();
    std::fs::write(dir.join("runs/old.mcap"), "an older run").unwrap();
    let link = dir.join("latest.mcap");
    std::os::unix::fs::symlink("runs/old.mcap", &link).unwrap();
    let mut w = LogWriter::create(&link).unwrap();
    assert_eq!(w.partial_path(), dir.join("runs/old.mcap.partial"));
    write_run(&mut w);
    assert_eq!(w.finish(RunEnd::Completed).unwrap(), dir.join("runs/old.mcap"));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_eq!(wairlog::read(&link).unwrap().run.unwrap().end, Some(RunEnd::Completed));
    let _ = std::fs::remove_dir_all(&dir);
}
