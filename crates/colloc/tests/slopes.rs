//! Open-loop plans of one trot cycle on slopes 0–90°, collocation accuracy, and the no-thrust
//! feasibility boundary at atan(μ_plan) ≈ 35°.

use colloc::{Plan, Planner, ProblemSettings, ScpSettings, ScpStatus};
use hrom::integrate::{rk4_step, Contact};
use hrom::layout::{self, standing_state};
use hrom::{Model, Params, State};
use nalgebra::Vector3;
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

/// Integrating HROM with the plan's interpolated inputs from its first state reproduces it.
#[test]
fn collocation_is_accurate() {
    let plan = plan_for(4);
    let m = Model::new(Params::husky(), 45f64.to_radians()).unwrap();
    let dt = 1e-4;
    let mut x = plan.x[0];
    let mut t = plan.start_time();
    let mut next = State::zeros();
    let (mut pos_err, mut ang_err): (f64, f64) = (0.0, 0.0);
    let steps = ((plan.end_time() - t) / dt).round() as usize;
    for s in 0..steps {
        let u = plan.input_at(t + 0.5 * dt);
        rk4_step(&m, &x, &u, dt, Contact::FromInput, &mut next);
        x = next;
        t = plan.start_time() + (s + 1) as f64 * dt;
        if (s + 1) % 50 == 0 {
            let xp = plan.state_at(t);
            pos_err = pos_err.max((layout::position(&x) - layout::position(&xp)).norm());
            let dr = layout::rotation(&xp).transpose() * layout::rotation(&x);
            ang_err = ang_err.max(hrom::so3::log(&dr).norm().to_degrees());
        }
    }
    println!(
        "collocation accuracy over {:.3} s: position {:.3e} m, attitude {:.3e} deg",
        plan.end_time() - plan.start_time(),
        pos_err,
        ang_err
    );
    assert!(pos_err < 5e-3 && ang_err < 1.0, "{pos_err} m {ang_err} deg");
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
