//! What the size bounds of [`colloc::bounds`] cost on this machine: one process per problem
//! size, so that the peak resident memory (`VmHWM`) is that problem's.
//!
//! `cargo run -p colloc --release --example size_bounds -- MODE FORMULATION KNOTS INTERVALS [ITERS [QP_ITERS]]`
//!
//! - `plan`: one open-loop [`Planner`] solve from standing on 45°, at most `ITERS` SCP iterations
//!   (default 60) of at most `QP_ITERS` Clarabel iterations (default 60) each;
//! - `mpc`: [`Mpc::new`] (which builds the QP structures of every contact pattern of a period)
//!   and 50 ticks at the closed loop's 50 Hz, the first a cold start of `ITERS` iterations
//!   (default 30).
//!
//! Prints the set-up and solve times and the peak resident memory (Linux `/proc`; 0 elsewhere).

use colloc::{Formulation, Mpc, MpcSettings, Planner, ProblemSettings, ScpSettings};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;
use std::time::Instant;

/// Peak resident set size of this process (MB), from `/proc/self/status`.
fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "MODE (plan|mpc) FORMULATION (full|torso) KNOTS INTERVALS [ITERS [QP_ITERS]]";
    let arg = |i: usize| args.get(i).unwrap_or_else(|| panic!("usage: {usage}"));
    let num = |i: usize, default: usize| args.get(i).map_or(default, |s| s.parse().expect(usage));
    let mode = arg(0).as_str();
    let formulation = Formulation::from_name(arg(1)).expect(usage);
    let knots: usize = arg(2).parse().expect(usage);
    let intervals: usize = arg(3).parse().expect(usage);
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).expect("valid model");
    let x0 = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let start = Instant::now();
    match mode {
        "plan" => {
            let ps =
                ProblemSettings { knots, intervals_per_period: intervals, formulation, ..Default::default() };
            let scp = ScpSettings {
                max_iterations: num(4, 60),
                qp_max_iter: num(5, 60) as u32,
                ..Default::default()
            };
            let mut planner = Planner::new(model, ps, scp).expect("valid settings");
            let setup = start.elapsed().as_secs_f64();
            let plan = planner.plan(0.0, &x0).expect("finite x0");
            let r = &plan.report;
            println!(
                "plan {} knots={knots} intervals={intervals}: set-up {setup:.2} s, solve {:.2} s ({} SCP iterations, {} QP iterations, {}), peak RSS {:.0} MB",
                formulation.as_str(),
                r.solve_time_s,
                r.scp_iterations,
                r.qp_iterations,
                r.status.as_str(),
                peak_rss_mb()
            );
        }
        "mpc" => {
            let mut s = MpcSettings::default();
            s.problem.knots = knots;
            s.problem.intervals_per_period = intervals;
            s.problem.formulation = formulation;
            s.cold_start_iterations = num(4, 30);
            s.scp.qp_max_iter = num(5, 30) as u32;
            let mut mpc = Mpc::new(model, s).expect("valid settings");
            let setup = start.elapsed().as_secs_f64();
            let mut ms = Vec::new();
            for i in 0..50 {
                let t0 = Instant::now();
                mpc.tick(0.02 * i as f64, &x0).expect("finite x0");
                ms.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            let cold = ms[0];
            let mut warm = ms[1..].to_vec();
            warm.sort_by(f64::total_cmp);
            println!(
                "mpc {} knots={knots} intervals={intervals}: set-up {setup:.2} s ({} structures), cold tick {cold:.0} ms, warm tick p50 {:.1} ms max {:.1} ms, peak RSS {:.0} MB",
                formulation.as_str(),
                mpc.structures_built(),
                warm[warm.len() / 2],
                warm[warm.len() - 1],
                peak_rss_mb()
            );
        }
        _ => panic!("usage: {usage}"),
    }
}
