//! Receding horizon: off-grid tick times (first interval shortened to the knot grid), warm
//! starts along a closed sequence, perturbed estimates.

use colloc::{Mpc, MpcSettings, PlanSample, ScpStatus};
use hrom::layout::{self, standing_state};
use hrom::{Model, Params};
use nalgebra::Vector3;

#[test]
fn off_grid_ticks_and_perturbed_estimates() {
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).unwrap();
    let settings = MpcSettings::default();
    let h = settings.problem.h();
    let mut mpc = Mpc::new(model, settings).unwrap();
    let mut x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let mut s = PlanSample::default();
    // 50 Hz, not a multiple of h = 62.5 ms
    let dt = 0.02;
    // worst defects of warm ticks (after the first five) whose horizon ends where the previous
    // plan's did, and of those whose horizon gained a knot (a tail interval without a warm start)
    let (mut worst_warm, mut worst_tail) = (0.0f64, 0.0f64);
    let (mut n_warm, mut n_tail) = (0, 0);
    let mut prev_end = f64::NEG_INFINITY;
    let gait = mpc.settings().problem.gait;
    for i in 0..40 {
        let t = i as f64 * dt;
        let plan = mpc.tick(t, &x).unwrap();
        let r = plan.report;
        assert!(
            !matches!(r.status, ScpStatus::QpFailed | ScpStatus::TrustRegionCollapsed),
            "tick {i}: {r:?}"
        );
        assert_eq!(plan.t[0], t);
        let k1 = plan.t[1] / h;
        assert!((k1 - k1.round()).abs() < 1e-9, "knot 1 off grid: {}", plan.t[1]);
        assert!(plan.t[1] > t);
        // planned stance at t matches the gait
        plan.sample(t + 1e-6, &mut s);
        for leg in 0..4 {
            assert_eq!(s.stance[leg], gait.in_stance(leg, t + 1e-6));
        }
        let end = plan.end_time();
        let rep = plan.report;
        // next estimate: the plan's prediction plus a small perturbation of the body velocity
        plan.sample(t + dt, &mut s);
        x = s.x;
        let v = layout::velocity(&x) + Vector3::new(0.01 * (i as f64).sin(), 0.0, 0.0);
        layout::set_velocity(&mut x, &v);
        if i > 5 {
            if end > prev_end + 1e-9 {
                worst_tail = worst_tail.max(rep.max_defect);
                n_tail += 1;
            } else {
                worst_warm = worst_warm.max(rep.max_defect);
                n_warm += 1;
            }
        }
        prev_end = end;
    }
    println!(
        "max defect over off-grid warm ticks: {worst_warm:.2e} ({n_warm} ticks within the previous horizon), {worst_tail:.2e} ({n_tail} ticks with a new tail interval)"
    );
    // 50 Hz against a 62.5 ms grid: a new knot every 3.125 ticks
    assert!(n_tail >= 10 && n_warm >= 20, "{n_tail} / {n_warm}");
    // One SCP iteration from the shifted plan, velocity kicks of up to 1 cm/s: the horizon the
    // previous plan covered stays near its converged defects (measured ≤ 6.0e-4, bound 2e-3);
    // a new tail interval, cold in the warm start, carries the rest (measured ≤ 9.7e-2, bound
    // 0.2; README, Known problems: "torso defects of 1e-6–1e-1, the largest at the newly added
    // last knot"). The old bound, 1.0 on all ticks, was 10× the worst.
    assert!(worst_warm < 2e-3, "warm-started defect {worst_warm}");
    assert!(worst_tail < 0.2, "defect with a new tail interval {worst_tail}");
}

/// Plant-like estimates: tilted body, feet slightly in the ground, off-grid start time; after a
/// reset the MPC cold-starts again.
#[test]
fn perturbed_start_and_reset() {
    let p = Params::husky();
    let model = Model::new(p, 30f64.to_radians()).unwrap();
    let mut mpc = Mpc::new(model, MpcSettings::default()).unwrap();
    let mut x = standing_state(&Vector3::new(0.05, -0.02, 0.301), p.nominal_height() - 0.003);
    let r = hrom::so3::exp(&Vector3::new(0.03, -0.02, 0.01));
    layout::set_rotation(&mut x, &r);
    layout::set_omega(&mut x, &Vector3::new(0.2, -0.1, 0.05));
    let t0 = 0.137;
    let plan = mpc.tick(t0, &x).unwrap();
    println!("cold start from a perturbed state: {:?}", plan.report);
    assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    let mut s = PlanSample::default();
    for i in 1..10 {
        let t = t0 + 0.05 * i as f64;
        mpc.sample(t, &mut s);
        let rep = mpc.tick(t, &s.x).unwrap().report;
        assert!(!matches!(rep.status, ScpStatus::QpFailed), "{rep:?}");
    }
    mpc.reset();
    let rep = mpc.tick(1.0, &x).unwrap().report;
    assert_eq!(rep.status, ScpStatus::Converged, "{rep:?}");
}

/// The largest friction-cone use `‖f_t‖ / (μ f_n)` about each foot's normal `n[leg]` over a
/// plan's loaded stance knots (f_n > 1 N).
fn cone_use_about(plan: &colloc::Plan, n: &[Vector3<f64>; 4], mu: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for (k, u) in plan.u.iter().enumerate() {
        for (leg, nl) in n.iter().enumerate() {
            let f = layout::grf(u, leg);
            let f_n = nl.dot(&f);
            if plan.force_ok[k][leg] && f_n > 1.0 {
                worst = worst.max((f - nl * f_n).norm() / (mu * f_n));
            }
        }
    }
    worst
}

/// Across a convex edge (the front feet's ground turned forward of the hind feet's: a crest)
/// every cone is planned at `transition_mu_scale · μ`; across a concave one (the slope steepens
/// ahead), and with the scale at 1, the plan uses its cones to μ.
#[test]
fn a_convex_edge_is_planned_inside_the_narrower_cone() {
    let p = Params::husky();
    let tilt = 25f64.to_radians();
    let ahead = |sign: f64| {
        let f = Vector3::new(sign * tilt.sin(), 0.0, tilt.cos());
        [f, f, Vector3::z(), Vector3::z()]
    };
    let run = |scale: f64, normals: [Vector3<f64>; 4]| {
        let mut s = MpcSettings::default();
        s.problem.local_cones = true;
        s.problem.grf_max = 40.0;
        s.problem.transition_mu_scale = scale;
        let mu = s.problem.mu;
        let mut mpc = Mpc::new(Model::new(p, 45f64.to_radians()).unwrap(), s).unwrap();
        mpc.set_foot_normals(&normals).unwrap();
        let x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
        let mut worst: f64 = 0.0;
        for i in 0..10 {
            let plan = mpc.tick(0.02 * f64::from(i), &x).unwrap();
            assert!(!matches!(plan.report.status, ScpStatus::QpFailed), "{:?}", plan.report);
            worst = worst.max(cone_use_about(plan, &normals, mu));
        }
        worst
    };
    let convex = run(0.8, ahead(1.0));
    let unscaled = run(1.0, ahead(1.0));
    let concave = run(0.8, ahead(-1.0));
    println!("cone use: convex, s 0.8: {convex:.3}; s 1: {unscaled:.3}; concave, s 0.8: {concave:.3}");
    assert!(convex <= 0.8 + 1e-3, "{convex}");
    assert!(unscaled > 0.85, "the plan uses its cones to μ without the margin: {unscaled}");
    assert!(concave > 0.85, "a concave edge keeps μ: {concave}");
}
