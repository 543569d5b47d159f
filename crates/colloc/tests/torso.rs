//! The torso-only transcription (legs condensed out by inverse kinematics) against the full one:
//! the same open-loop problems, the same answers up to the joint boxes, far cheaper QPs.

use colloc::{Formulation, Plan, Planner, ProblemSettings, ScpSettings, ScpStatus};
use hrom::layout::{self, standing_state};
use hrom::{Model, Params};
use nalgebra::Vector3;

fn plan(deg: f64, formulation: Formulation, thrust_max: f64, terminal_velocity: bool) -> Plan {
    let p = Params::husky();
    let m = Model::new(p, deg.to_radians()).unwrap();
    let ps = ProblemSettings { formulation, thrust_max, terminal_velocity, ..ProblemSettings::default() };
    let mut pl = Planner::new(m, ps, ScpSettings::default()).unwrap();
    let x0 = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let plan = pl.plan(0.0, &x0).unwrap();
    let r = &plan.report;
    println!(
        "{deg:>4}° {formulation:?} T_max {thrust_max}: {:?} it {} defect {:.1e} (paper form {:.1e}) foot {:.1e} nu {:.1e} cone {:.6} mean thrust {:.2} N  {:.0} ms",
        r.status, r.scp_iterations, r.max_defect, r.max_defect_full, r.max_foot_error,
        r.max_virtual_control, r.max_cone_use, r.mean_thrust_n, r.solve_time_s * 1e3
    );
    plan
}

/// Torso plans converge to the tolerances — including the paper-form defect over all 18
/// torso entries — with every foot on its target (the condensation keeps the feet exact), every
/// stance knot in its cone, and the full transcription's thrust within 10 % (+ 0.5 N).
#[test]
fn torso_plans_agree_with_full_plans() {
    for deg in [0.0, 45.0, 90.0] {
        let t = plan(deg, Formulation::Torso, 78.48, false);
        let f = plan(deg, Formulation::Full, 78.48, false);
        let (rt, rf) = (&t.report, &f.report);
        assert_eq!(rt.status, ScpStatus::Converged, "{deg}°: {rt:?}");
        assert_eq!(rf.status, ScpStatus::Converged, "{deg}°: {rf:?}");
        assert!(rt.max_defect_full <= 1e-6 && rt.max_virtual_control <= 1e-8, "{rt:?}");
        assert!(rt.max_foot_error <= 1e-9, "feet off their targets: {rt:?}");
        assert!(rt.max_cone_use <= 1.0 + 1e-6, "{rt:?}");
        for (k, u) in t.u.iter().enumerate() {
            for leg in 0..4 {
                if !t.force_ok[k][leg] {
                    assert_eq!(layout::grf(u, leg).norm(), 0.0, "swing foot with force");
                }
            }
        }
        let tol = 0.1 * rf.mean_thrust_n + 0.5;
        assert!(
            (rt.mean_thrust_n - rf.mean_thrust_n).abs() <= tol,
            "{deg}°: mean thrust {} (torso) vs {} (full)",
            rt.mean_thrust_n,
            rf.mean_thrust_n
        );
    }
}

/// The no-thrust boundary at atan(μ_plan) ≈ 35° holds for the torso transcription as well
/// (terminal velocity required, as for the full one).
#[test]
fn torso_no_thrust_boundary() {
    let below = plan(30.0, Formulation::Torso, 0.0, true);
    assert_eq!(below.report.status, ScpStatus::Converged, "{:?}", below.report);
    let above = plan(40.0, Formulation::Torso, 0.0, true);
    assert_eq!(above.report.status, ScpStatus::Infeasible, "{:?}", above.report);
    assert!(above.report.max_virtual_control > 1e-6, "{:?}", above.report);
}
