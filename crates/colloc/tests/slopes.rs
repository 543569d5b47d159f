//! Open-loop plans of one trot cycle on slopes 0–90°, collocation accuracy, and the no-thrust
//! feasibility boundary at atan(μ_plan) ≈ 35°.

use colloc::{Formulation, Plan, Planner, ProblemSettings, ScpSettings, ScpStatus};
use hrom::integrate::{rk4_step, Contact};
use hrom::layout::{self, standing_state};
use hrom::so3::skew;
use hrom::{Model, Params, State};
use nalgebra::{Matrix3, Vector3};
use std::sync::OnceLock;

const SLOPES: [f64; 7] = [0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0];

fn x0() -> State {
    let p = Params::husky();
    standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height())
}

fn solve(deg: f64, thrust_max: f64) -> Plan {
    solve_with(deg, thrust_max, false)
}

fn solve_with(deg: f64, thrust_max: f64, terminal_velocity: bool) -> Plan {
    let m = Model::new(Params::husky(), deg.to_radians()).unwrap();
    let ps = ProblemSettings { thrust_max, terminal_velocity, ..ProblemSettings::default() };
    let mut pl = Planner::new(m, ps, ScpSettings::default()).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    let r = &plan.report;
    println!(
        "slope {deg:>4}° T_max {thrust_max:>5}: {:?} it {} max_defect {:.2e} (full vec(R) {:.2e}) foot {:.2e} nu {:.2e} cone {:.6} mean thrust {:.2} N peak {:.2} N  {:.2} s",
        r.status, r.scp_iterations, r.max_defect, r.max_defect_full, r.max_foot_error,
        r.max_virtual_control, r.max_cone_use, r.mean_thrust_n, r.peak_thrust_n, r.solve_time_s
    );
    plan
}

fn plan_for(i: usize) -> &'static Plan {
    static CACHE: [OnceLock<Plan>; 7] = [const { OnceLock::new() }; 7];
    CACHE[i].get_or_init(|| solve(SLOPES[i], 78.48))
}

fn check_converged(i: usize) {
    let plan = plan_for(i);
    let r = &plan.report;
    assert_eq!(r.status, ScpStatus::Converged, "slope {}°: {r:?}", SLOPES[i]);
    assert!(r.max_defect <= 1e-6 && r.max_virtual_control <= 1e-8, "{r:?}");
    // every stance knot inside its cone
    for (k, u) in plan.u.iter().enumerate() {
        for leg in 0..4 {
            let f = layout::grf(u, leg);
            if plan.force_ok[k][leg] {
                assert!(f.xy().norm() <= (1.0 + 1e-6) * 0.7 * f.z + 1e-9, "knot {k} leg {leg} {f:?}");
            } else {
                assert_eq!(f.norm(), 0.0, "swing foot with force");
            }
        }
    }
}

#[test]
fn slope_00_converges() {
    check_converged(0);
}
#[test]
fn slope_10_converges() {
    check_converged(1);
}
#[test]
fn slope_20_converges() {
    check_converged(2);
}
#[test]
fn slope_30_converges() {
    check_converged(3);
}
#[test]
fn slope_45_converges() {
    check_converged(4);
}
#[test]
fn slope_60_converges() {
    check_converged(5);
}
#[test]
fn slope_90_converges() {
    check_converged(6);
}

#[test]
fn mean_thrust_rises_with_slope() {
    let t: Vec<f64> = (0..7).map(|i| plan_for(i).report.mean_thrust_n).collect();
    println!("mean thrust by slope: {t:?}");
    for w in t.windows(2) {
        assert!(w[1] > w[0], "{t:?}");
    }
}

/// Integrating the model with the plan's interpolated inputs from its first state reproduces the
/// plan, for both transcriptions at 45°: the full one through HROM (`rk4_step`, f_ROM with the
/// plan's joint accelerations), the torso one through the torso dynamics it transcribes (moment
/// arms from the stance feet's contact points, `J ω̇ = −ω × Jω + Rᵀ Σ (c_i − p_b) × u_g,i`; its
/// `u_L` are central differences for the leg controller, not a model input).
///
/// Position: `m p̈ = m g_S + Σ u_g + u_T` is linear in time between knots, so the COM path is a
/// cubic and Hermite–Simpson reproduces it exactly; what is left is the integration's error. The
/// full plan's integration holds the input at each step's midpoint (an error ∝ dt²), over 128 and
/// 256 steps per 1/32 s interval (exact in binary; no step straddles a knot, where the input
/// kinks): the error must fall 4× (measured 4.0000) and Richardson's `(4 p_256 − p_128) / 3` meet
/// the plan to round-off — 8192 steps × ½ ulp of 0.3 m ≈ 2.3e-13 m, ×5/3 by the extrapolation:
/// bound 1e-12 m, measured 6.8e-15 m (before extrapolation 1.6e-8 m). The torso integration
/// samples the input at the RK4 stages (fourth order): bound 1e-12 m, measured 1.7e-14 m.
///
/// Attitude: the plan departs from the model by its paper-form defect per interval (full 7.9e-5
/// in vec R, torso 3.3e-8), grown by the attitude's instability under the stance forces' moment.
/// Measured over knots and mid-intervals: full 0.0241° (0.0231° with twice the step: the plan's
/// error, not the integration's), torso 1.46e-3° (3.3e-4° at the knots alone); bounds 0.05° and
/// 3e-3°, ≈ 2× (the old bound was 1°).
#[test]
fn collocation_is_accurate() {
    let m = Model::new(Params::husky(), 45f64.to_radians()).unwrap();
    let full = plan_for(4);
    let torso = {
        let ps = ProblemSettings { formulation: Formulation::torso(), ..ProblemSettings::default() };
        Planner::new(m, ps, ScpSettings::default()).unwrap().plan(0.0, &x0()).unwrap()
    };
    for plan in [full, &torso] {
        assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    }
    // knots and interval midpoints
    let times = |plan: &Plan| -> Vec<f64> {
        (0..2 * plan.knots() - 1)
            .map(|j| if j % 2 == 0 { plan.t[j / 2] } else { 0.5 * (plan.t[j / 2] + plan.t[j / 2 + 1]) })
            .collect()
    };
    let attitude_deg = |x: &Matrix3<f64>, plan: &Plan, t: f64| {
        hrom::so3::log(&(layout::rotation(&plan.state_at(t)).transpose() * x)).norm().to_degrees()
    };

    // Full: HROM at the knots and midpoints, `per` steps per interval.
    let run = |per: usize| -> Vec<State> {
        let mut out = vec![full.x[0]];
        let (mut x, mut next) = (full.x[0], State::zeros());
        for k in 0..full.knots() - 1 {
            let dt = (full.t[k + 1] - full.t[k]) / per as f64;
            for s in 0..per {
                let u = full.input_at(full.t[k] + (s as f64 + 0.5) * dt);
                rk4_step(&m, &x, &u, dt, Contact::FromInput, &mut next);
                x = next;
                if s + 1 == per / 2 || s + 1 == per {
                    out.push(x);
                }
            }
        }
        out
    };
    let (coarse, fine) = (run(128), run(256));
    let (mut e_coarse, mut e_fine, mut e_extrapolated): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let (mut ang, mut ang_coarse): (f64, f64) = (0.0, 0.0);
    for (j, &t) in times(full).iter().enumerate() {
        let pp = layout::position(&full.state_at(t));
        let (pc, pf) = (layout::position(&coarse[j]), layout::position(&fine[j]));
        e_coarse = e_coarse.max((pc - pp).norm());
        e_fine = e_fine.max((pf - pp).norm());
        e_extrapolated = e_extrapolated.max(((pf * 4.0 - pc) / 3.0 - pp).norm());
        ang = ang.max(attitude_deg(&layout::rotation(&fine[j]), full, t));
        ang_coarse = ang_coarse.max(attitude_deg(&layout::rotation(&coarse[j]), full, t));
    }
    let ratio = e_coarse / e_fine;
    println!(
        "full: position {e_coarse:.3e} / {e_fine:.3e} m at 128 / 256 steps per interval (ratio {ratio:.4}), extrapolated {e_extrapolated:.2e} m; attitude {ang:.4e}° ({ang_coarse:.4e}° at 128)"
    );
    assert!((ratio - 4.0).abs() < 0.01, "full: position error ratio {ratio}, not the integration's dt²");
    assert!(e_extrapolated < 1e-12, "full: extrapolated position error {e_extrapolated} m");
    assert!(ang < 0.05, "full: attitude error {ang}°");

    // Torso: its own dynamics, RK4 with the input at the stages, 64 steps per interval.
    #[derive(Clone, Copy)]
    struct Torso {
        p: Vector3<f64>,
        v: Vector3<f64>,
        r: Matrix3<f64>,
        w: Vector3<f64>,
    }
    let params = m.params;
    let rate = |s: &Torso, t: f64, k: usize| {
        let u = torso.input_at(t);
        let mut force = params.mass * m.gravity_s() + layout::thrust(&u);
        let mut tau = -s.w.cross(&params.inertia.component_mul(&s.w));
        for leg in 0..4 {
            let f = layout::grf(&u, leg);
            if f != Vector3::zeros() {
                // a foot carries force only over a stance interval, on one point
                let c = torso.foot_target[k][leg];
                assert!(torso.stance[k][leg] && c == torso.foot_target[k + 1][leg], "interval {k} leg {leg}");
                tau += s.r.transpose() * (c - s.p).cross(&f);
            }
            force += f;
        }
        Torso { p: s.v, v: force / params.mass, r: s.r * skew(&s.w), w: tau.component_div(&params.inertia) }
    };
    let step = |a: &Torso, d: &[(&Torso, f64)]| {
        let mut b = *a;
        for (k, h) in d {
            b.p += k.p * *h;
            b.v += k.v * *h;
            b.r += k.r * *h;
            b.w += k.w * *h;
        }
        b
    };
    let x = torso.x[0];
    let mut s = Torso {
        p: layout::position(&x),
        v: layout::velocity(&x),
        r: layout::rotation(&x),
        w: layout::omega(&x),
    };
    let (mut pos, mut ang): (f64, f64) = (0.0, 0.0);
    let ts = times(&torso);
    let per = 64;
    for k in 0..torso.knots() - 1 {
        let dt = (torso.t[k + 1] - torso.t[k]) / per as f64;
        for i in 0..per {
            let t = torso.t[k] + i as f64 * dt;
            let k1 = rate(&s, t, k);
            let k2 = rate(&step(&s, &[(&k1, dt / 2.0)]), t + dt / 2.0, k);
            let k3 = rate(&step(&s, &[(&k2, dt / 2.0)]), t + dt / 2.0, k);
            let k4 = rate(&step(&s, &[(&k3, dt)]), t + dt, k);
            s = step(&s, &[(&k1, dt / 6.0), (&k2, dt / 3.0), (&k3, dt / 3.0), (&k4, dt / 6.0)]);
            if i + 1 == per / 2 || i + 1 == per {
                let t = ts[2 * k + if i + 1 == per { 2 } else { 1 }];
                pos = pos.max((s.p - layout::position(&torso.state_at(t))).norm());
                ang = ang.max(attitude_deg(&s.r, &torso, t));
            }
        }
    }
    println!("torso: position {pos:.2e} m, attitude {ang:.4e}° (torso dynamics, contact-point moment arms)");
    assert!(pos < 1e-12, "torso: position error {pos} m");
    assert!(ang < 3e-3, "torso: attitude error {ang}°");
}

/// Without thrust the legs alone cannot climb steeper than atan(0.7) ≈ 35°: with the terminal
/// velocity required (the plan must climb, not slide back) 30° converges and 40° is infeasible.
#[test]
fn no_thrust_feasibility_boundary() {
    let below = solve_with(30.0, 0.0, true);
    assert_eq!(below.report.status, ScpStatus::Converged, "{:?}", below.report);
    assert_eq!(below.report.peak_thrust_n, 0.0);
    let above = solve_with(40.0, 0.0, true);
    assert_eq!(above.report.status, ScpStatus::Infeasible, "{:?}", above.report);
    assert!(above.report.max_virtual_control > 1e-6, "{:?}", above.report);
}
