//! MPC tick latency over a closed sequence: ≥ 1000 ticks of the default MPC on a 45° slope,
//! each tick fed the state its previous plan predicts one tick later (an HROM-only closed loop
//! without plant error). Prints p50 / p99 / max of the tick time and the SCP status counts.
//!
//! `cargo run -p colloc --release --example mpc_latency [-- TICKS [SLOPE_DEG]]`
//!
//! Environment overrides for experiments: `MPC_KNOTS`, `MPC_ITERS` (SCP iterations per tick),
//! `MPC_QPTOL` (Clarabel tolerance of warm ticks; the cold start keeps `cold_start_qp_tol`),
//! `MPC_FORM` (`full` | `torso`, the transcription), `MPC_DT` (tick period in s, default the knot step h; 0.02 is the closed loop's 50 Hz);
//! `MPC_TRACE=1` prints every tick (status, defects per interval, time).
//! The first (cold-start) tick is included in the statistics.

use colloc::{Mpc, MpcSettings, PlanSample, ScpStatus};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let ticks: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(1000);
    let slope: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(45.0);
    let p = Params::husky();
    let model = Model::new(p, slope.to_radians()).expect("valid model");
    let mut settings = MpcSettings::default();
    if let Ok(v) = std::env::var("MPC_ITERS") {
        settings.scp.max_iterations = v.parse().expect("MPC_ITERS");
    }
    if let Ok(v) = std::env::var("MPC_QPTOL") {
        settings.scp.qp_tol = v.parse().expect("MPC_QPTOL");
    }
    if std::env::var_os("MPC_NOREF").is_some() {
        settings.scp.qp_refinement = false;
    }
    if let Ok(v) = std::env::var("MPC_FORM") {
        settings.problem.formulation = colloc::Formulation::from_name(&v)
            .unwrap_or_else(|| panic!("MPC_FORM must be one of {:?}", colloc::Formulation::NAMES));
    }
    if let Ok(v) = std::env::var("MPC_KNOTS") {
        settings.problem.knots = v.parse().expect("MPC_KNOTS");
    }
    // tick period: the knot step by default, `MPC_DT` (s) for the closed loop's cadence (0.02)
    let dt = std::env::var("MPC_DT").ok().and_then(|v| v.parse().ok()).unwrap_or(settings.problem.h());
    let mut mpc = Mpc::new(model, settings).expect("valid settings");
    let prebuilt = mpc.structures_built();
    let mut x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let mut times = Vec::with_capacity(ticks);
    let mut counts = [0usize; 5];
    let mut sample = PlanSample::default();
    for i in 0..ticks {
        let t = i as f64 * dt;
        let start = Instant::now();
        let plan = mpc.tick(t, &x).expect("finite state");
        times.push(start.elapsed().as_secs_f64() * 1e3);
        counts[match plan.report.status {
            ScpStatus::Converged => 0,
            ScpStatus::MaxIterations => 1,
            ScpStatus::Infeasible => 2,
            ScpStatus::TrustRegionCollapsed => 3,
            ScpStatus::QpFailed => 4,
        }] += 1;
        if std::env::var_os("MPC_TRACE").is_some() {
            let r = &plan.report;
            let per: Vec<String> = (0..plan.knots() - 1)
                .map(|k| {
                    let h = plan.t[k + 1] - plan.t[k];
                    let (xc, uc) = colloc::transcription::midpoint(
                        &plan.x[k],
                        &plan.x[k + 1],
                        &plan.xdot[k],
                        &plan.xdot[k + 1],
                        &plan.u[k],
                        &plan.u[k + 1],
                        h,
                    );
                    let mut fc = hrom::State::zeros();
                    model.f(&xc, &uc, &mut fc);
                    let d = colloc::transcription::defect(
                        &plan.x[k],
                        &plan.x[k + 1],
                        &plan.xdot[k],
                        &plan.xdot[k + 1],
                        &fc,
                        h,
                    );
                    format!("{:.0e}", d.amax())
                })
                .collect();
            eprintln!("  per-interval defect {}", per.join(" "));
            eprintln!(
                "tick {i} {:?} it {} qpit {} defect {:.2e} foot {:.2e} nu {:.2e} cone {:.3} thrust {:.1} r {:.2e} {:.1} ms",
                r.status, r.scp_iterations, r.qp_iterations, r.max_defect, r.max_foot_error, r.max_virtual_control,
                r.max_cone_use, r.mean_thrust_n, r.trust_radius, times[i]
            );
        }
        mpc.sample(t + dt, &mut sample);
        x = sample.x;
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let q = |f: f64| sorted[((sorted.len() - 1) as f64 * f).round() as usize];
    println!(
        "MPC tick ({} knots, h = {:.4} s, {} SCP iterations/tick, tick every {:.4} s), {} ticks on {slope}°:",
        mpc.settings().problem.knots,
        mpc.settings().problem.h(),
        mpc.settings().scp.max_iterations,
        dt,
        ticks
    );
    println!(
        "  p50 {:.3} ms  p99 {:.3} ms  max {:.3} ms  mean {:.3} ms",
        q(0.5),
        q(0.99),
        sorted[sorted.len() - 1],
        times.iter().sum::<f64>() / times.len() as f64
    );
    println!(
        "  status: converged {} max_iterations {} infeasible {} trust_region_collapsed {} qp_failed {}",
        counts[0], counts[1], counts[2], counts[3], counts[4]
    );
    println!(
        "  final: x = {:.3} m along the slope, last max_defect {:.2e}",
        x[hrom::layout::P_B],
        mpc.plan().report.max_defect
    );
    println!(
        "  QP structures: {prebuilt} built by Mpc::new, {} during the ticks",
        mpc.structures_built() - prebuilt
    );
}
