//! Measures logging cost at the closed loop's rates: 1 kHz series (grf, cone use, thrust, joints,
//! body), 100 Hz scene + tf with 13 links, 50 Hz MPC + plan. Prints wall time per simulated
//! second. Run: `cargo run -p wairlog --release --example log_throughput [SIM_SECONDS]`.

use std::time::Instant;

use wairlog::{
    ns_from_secs, BodySample, ConeSample, GrfSample, JointSample, LinkShape, LinkVisual, LogWriter,
    MpcSample, PlanSample, Pose, RunEnd, SceneFrame, ThrustSample,
};

fn main() -> Result<(), wairlog::Error> {
    let sim_s: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(20.0);
    let path = std::env::temp_dir().join("wairlog-throughput.mcap");
    let mut w = LogWriter::create(&path)?;
    let mut frame = SceneFrame {
        slope_rad: 45f64.to_radians(),
        contact: [true, false, false, true],
        grf: [[-5.0, 0.0, 20.0], [0.0; 3], [0.0; 3], [-4.0, 1.0, 18.0]],
        thrust: [-20.0, 0.0, 5.0],
        ..SceneFrame::default()
    };
    let steps = (sim_s * 1000.0) as u64;
    let start = Instant::now();
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        let ns = ns_from_secs(t);
        let x = 0.15 * t;
        let c = k % 500 < 250;
        w.write(ns, &GrfSample::new([c, !c, !c, c], [[1.0, 2.0, 30.0 + t]; 4], [[x, 0.0, 0.0]; 4]))?;
        w.write(ns, &ConeSample::new(1.0, [c, !c, !c, c], [Some(0.4), None, None, Some(0.5)]))?;
        w.write(ns, &ThrustSample::new([-30.0, 0.0, 10.0 + t], 62.0))?;
        w.write(ns, &JointSample::new([t; 12], [0.5; 12], [1.5; 12]))?;
        w.write(
            ns,
            &BodySample {
                position: [x, 0.0, 0.2585],
                velocity: [0.15, 0.0, 0.0],
                speed_along_slope: 0.15,
                ..BodySample::default()
            },
        )?;
        if k % 10 == 0 {
            frame.body = Pose { position: [x, 0.0, 0.2585], ..Pose::IDENTITY };
            frame.links.clear();
            for i in 0..13 {
                frame.links.push(LinkVisual {
                    name: format!("link{i}"),
                    shape: LinkShape::Box,
                    pose: Pose { position: [x + 0.01 * i as f64, 0.0, 0.2], ..Pose::IDENTITY },
                    size: [0.1, 0.02, 0.02],
                    color: [0.5, 0.5, 0.5, 1.0],
                });
            }
            frame.planned_path.clear();
            frame.planned_path.extend((0..21).map(|j| [x + 0.00375 * j as f64, 0.0, 0.2585]));
            w.write_scene(ns, &frame)?;
        }
        if k % 20 == 0 {
            w.write(
                ns,
                &MpcSample { solve_ms: 3.5, status: "Converged".into(), scp_iterations: 4, max_defect: 1e-7 },
            )?;
            w.write(
                ns,
                &PlanSample {
                    t0: t,
                    dt: vec![0.025; 21],
                    points: vec![[x, 0.0, 0.2585].into(); 21],
                    thrust: vec![[-30.0, 0.0, 10.0].into(); 21],
                },
            )?;
        }
    }
    let n = w.total_messages();
    let path = w.finish(RunEnd::Completed)?;
    let wall = start.elapsed().as_secs_f64();
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    println!(
        "{sim_s} s simulated: {n} messages in {wall:.3} s wall ({:.0} msg/s, {:.2} ms wall per sim second, {:.1} µs/msg), file {:.2} MB",
        n as f64 / wall,
        1e3 * wall / sim_s,
        1e6 * wall / n as f64,
        bytes as f64 / 1e6
    );
    let t0 = Instant::now();
    let log = wairlog::read(&path)?;
    println!(
        "read back (series only): {} grf samples in {:.3} s",
        log.grf.map_or(0, |s| s.len()),
        t0.elapsed().as_secs_f64()
    );
    let t0 = Instant::now();
    let log = wairlog::read_with(&path, wairlog::ReadOptions { scene: true })?;
    println!(
        "read back with scene: {} snapshots in {:.3} s",
        log.scene.map_or(0, |s| s.len()),
        t0.elapsed().as_secs_f64()
    );
    if std::env::var_os("WAIRLOG_KEEP").is_none() {
        let _ = std::fs::remove_file(&path);
    }
    Ok(())
}
