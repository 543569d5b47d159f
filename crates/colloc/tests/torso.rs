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
/// stance knot in its cone, and the full transcription's thrust where thrust carries load.
///
/// Mean thrust, torso / full: 0.63 / 0.96 N at 0°, 12.27 / 12.75 N at 45°, 42.91 / 43.10 N at
/// 90°. At 45° and 90° thrust holds what the cone cannot (μ_plan 0.7 < tan θ) and the two agree
/// within 5 % (measured 3.8 % and 0.44 %). On flat ground the legs alone can hold the robot and
/// thrust is trim set by the costs (the full plan's leg-posture cost turns the body): the two
/// differ by a third there, so the claim is only that both stay below 2 % of the weight (measured
/// 1.0 % and 1.5 % of 62 N). The old tolerance, 10 % + 0.5 N, passed 0.63 against 0.96 N as
/// agreement.
#[test]
fn torso_plans_agree_with_full_plans() {
    for deg in [0.0, 45.0, 90.0] {
        let t = plan(deg, Formulation::torso(), 78.48, false);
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
        let (tt, tf) = (rt.mean_thrust_n, rf.mean_thrust_n);
        if deg == 0.0 {
            let weight = Params::husky().mass * 9.81;
            assert!(tt < 0.02 * weight && tf < 0.02 * weight, "0°: mean thrust {tt} (torso), {tf} (full) N");
        } else {
            assert!((tt - tf).abs() <= 0.05 * tf, "{deg}°: mean thrust {tt} (torso) vs {tf} (full)");
        }
    }
}

/// The no-thrust boundary at atan(μ_plan) ≈ 35° holds for the torso transcription as well
/// (terminal velocity required, as for the full one).
#[test]
fn torso_no_thrust_boundary() {
    let below = plan(30.0, Formulation::torso(), 0.0, true);
    assert_eq!(below.report.status, ScpStatus::Converged, "{:?}", below.report);
    let above = plan(40.0, Formulation::torso(), 0.0, true);
    assert_eq!(above.report.status, ScpStatus::Infeasible, "{:?}", above.report);
    assert!(above.report.max_virtual_control > 1e-6, "{:?}", above.report);
}

fn torso_settings() -> ProblemSettings {
    ProblemSettings { formulation: Formulation::torso(), ..ProblemSettings::default() }
}

fn plan_with(deg: f64, ps: ProblemSettings) -> Plan {
    let p = Params::husky();
    let m = Model::new(p, deg.to_radians()).unwrap();
    let mut pl = Planner::new(m, ps, ScpSettings::default()).unwrap();
    let x0 = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    pl.plan(0.0, &x0).unwrap()
}

/// Largest stance leg length over knots k ≥ 1 (m).
fn max_stance_length(plan: &Plan) -> f64 {
    let mut m: f64 = 0.0;
    for k in 1..plan.knots() {
        for leg in 0..4 {
            if plan.force_ok[k][leg] {
                m = m.max(layout::leg_q(&plan.x[k], leg).z);
            }
        }
    }
    m
}

/// A body reference the legs cannot reach (COM 0.42 m above the slope): the reach rows hold every
/// stance leg at its bound (2 mm inside the 0.38 m limit) with the force-carrying feet exactly on their touchdown points
/// and the dynamics satisfied. (Some swing targets are then out of reach too: the IK clamps those
/// legs, the plan reports their foot error and the status `infeasible`.)
#[test]
fn reach_bound_holds_the_stance_legs() {
    let p = Params::husky();
    let r_max = p.limits.r[1];
    let mut ps = torso_settings();
    ps.reference.height = 0.42;
    let plan = plan_with(20.0, ps);
    let r = &plan.report;
    println!("reach: {r:?}, max stance leg {:.4} m", max_stance_length(&plan));
    assert!(matches!(r.status, ScpStatus::Converged | ScpStatus::Infeasible), "{r:?}");
    assert!(r.max_defect <= 1e-6 && r.max_virtual_control <= 1e-8, "{r:?}");
    for k in 1..plan.knots() {
        for leg in 0..4 {
            if plan.force_ok[k][leg] {
                let e =
                    (plan.foot_target[k][leg] - hrom::kinematics::foot_position(&p, &plan.x[k], leg)).amax();
                assert!(e <= 1e-9, "knot {k} leg {leg}: stance foot {e} m off its point");
            }
        }
    }
    let longest = max_stance_length(&plan);
    assert!(longest <= r_max + 1e-6, "stance leg {longest} m beyond {r_max} m");
    // the row sits 2 mm inside the limit (margin for its second-order creep) and binds there
    assert!(longest >= r_max - 2.5e-3, "the bound should bind: longest stance leg {longest} m");
}

/// Largest |joint torque| the plan's stance forces need from the plant's knee legs (N·m).
fn max_stance_torque(plan: &Plan) -> f64 {
    let p = Params::husky();
    let mut m: f64 = 0.0;
    for k in 0..plan.knots() {
        let rt = layout::rotation(&plan.x[k]).transpose();
        for leg in 0..4 {
            if plan.force_ok[k][leg] {
                let map =
                    hrom::kinematics::KneeLeg::from_params(&p).torque_map(&layout::leg_q(&plan.x[k], leg));
                m = m.max((map * rt * layout::grf(&plan.u[k], leg)).amax());
            }
        }
    }
    m
}

/// With `joint_torque_max` the stance forces need at most that torque at every knot (the unbounded
/// plan needs more, so the bound binds).
#[test]
fn joint_torque_bound_holds_at_stance_knots() {
    let free = plan_with(45.0, torso_settings());
    let bound = 4.0;
    let plan = plan_with(45.0, ProblemSettings { formulation: torque_bound(bound), ..torso_settings() });
    let (tf, tb) = (max_stance_torque(&free), max_stance_torque(&plan));
    println!(
        "stance torque: free {tf:.2} N·m, bounded {tb:.3} N·m; mean thrust {:.2} → {:.2} N",
        free.report.mean_thrust_n, plan.report.mean_thrust_n
    );
    assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    assert!(tf > bound + 0.5, "unbounded plan needs only {tf} N·m");
    // linearised about the iterate's leg posture: the converged plan meets it to 1e-5 N·m
    assert!(tb <= bound + 1e-4, "{tb} N·m > {bound}");
}

/// The torso transcription with joint-torque rows at `tau_max` (N·m).
fn torque_bound(tau_max: f64) -> Formulation {
    Formulation::Torso { joint_torque_max: tau_max }
}

/// The torque rows are the torso transcription's own setting (the full one has none to
/// ignore); a negative bound is an error naming the field.
#[test]
fn joint_torque_bound_is_validated() {
    let m = Model::new(Params::husky(), 0.5).unwrap();
    let ps = ProblemSettings { formulation: torque_bound(-1.0), ..ProblemSettings::default() };
    match Planner::new(m, ps, ScpSettings::default()) {
        Err(colloc::CollocError::OutOfRange { field, .. }) => {
            assert_eq!(field, "formulation.joint_torque_max")
        }
        other => panic!("expected an error naming joint_torque_max, got {:?}", other.map(|_| ())),
    }
}

/// Every slope of the list: torso plans of one trot cycle converge with the paper-form
/// defect (all 18 torso entries, vec(R) included) ≤ 1e-6, virtual control ≤ 1e-8, every stance
/// knot inside its cone, and mean thrust rising with slope.
#[test]
fn torso_plans_meet_the_paper_form_defect_on_every_slope() {
    let mut last = -1.0;
    for deg in [0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0] {
        let r = plan(deg, Formulation::torso(), 78.48, false).report;
        assert_eq!(r.status, ScpStatus::Converged, "{deg}°: {r:?}");
        assert!(r.max_defect_full <= 1e-6 && r.max_virtual_control <= 1e-8, "{deg}°: {r:?}");
        assert!(r.max_cone_use <= 1.0 + 1e-6, "{deg}°: {r:?}");
        assert!(r.mean_thrust_n > last, "{deg}°: mean thrust {} after {last}", r.mean_thrust_n);
        last = r.mean_thrust_n;
    }
}

/// Hard reach and torque rows relax with the trust radius: from an iterate beyond either bound a
/// small trust region still gives a feasible QP (a review found both rows infeasible below a
/// radius of ≈ 0.15: `QpFailed` after two iterations where the full transcription converged).
#[test]
fn reach_and_torque_rows_stay_feasible_in_a_small_trust_region() {
    let p = Params::husky();
    let x0 = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let scp = ScpSettings { trust_init: 0.05, ..ScpSettings::default() };
    let mut high = torso_settings();
    high.reference.height = 0.42;
    let weak = ProblemSettings { formulation: torque_bound(3.0), ..torso_settings() };
    for (deg, ps, what) in [(20.0, high, "reach"), (0.0, weak, "torque")] {
        let m = Model::new(p, f64::to_radians(deg)).unwrap();
        let r = Planner::new(m, ps, scp).unwrap().plan(0.0, &x0).unwrap().report;
        println!("{what}: {r:?}");
        assert!(!matches!(r.status, ScpStatus::QpFailed | ScpStatus::TrustRegionCollapsed), "{what}: {r:?}");
        assert!(r.max_virtual_control <= 1e-8, "{what}: {r:?}");
    }
}

/// Stance lean (`Reference::lean`): the footholds move `h tan θ` down the slope, and the thrust-
/// less plan's joint torques (its stance forces through the plant's knee-leg map) fall, because
/// the legs stand plumb under the COM instead of carrying the pitching moment `m g sin θ h`.
#[test]
fn lean_moves_footholds_down_the_slope_and_unloads_the_joints() {
    let p = Params::husky();
    let (deg, height) = (30.0f64, 0.20);
    let run = |lean: f64| {
        let m = Model::new(p, deg.to_radians()).unwrap();
        let mut ps = ProblemSettings {
            formulation: Formulation::torso(),
            thrust_max: 0.0,
            mu: 0.85,
            gait: colloc::GaitSchedule::walking_trot(),
            ..ProblemSettings::default()
        };
        ps.reference.height = height;
        ps.reference.lean = lean;
        let mut pl = Planner::new(m, ps, ScpSettings::default()).unwrap();
        let shift = ps.reference.lean_shift(deg.to_radians(), &p);
        let x0 = standing_state(&Vector3::from(ps.reference.leaned_posture(deg.to_radians(), &p)), height);
        let plan = pl.plan(0.0, &x0).unwrap();
        // feet that landed inside the horizon, relative to their hip's projection (x of S)
        let mut offsets = Vec::new();
        let mut tau_max = 0.0f64;
        for k in 0..plan.x.len() {
            let com = layout::position(&plan.x[k]);
            for leg in 0..4 {
                if !plan.force_ok[k][leg] {
                    continue;
                }
                let q = layout::leg_q(&plan.x[k], leg);
                let map = hrom::kinematics::KneeLeg::from_params(&p).torque_map(&q)
                    * layout::rotation(&plan.x[k]).transpose();
                tau_max = tau_max.max((map * layout::grf(&plan.u[k], leg)).amax());
                let foot = hrom::kinematics::foot_position(&p, &plan.x[k], leg);
                offsets.push(foot.x - com.x - p.hip_offset[leg].x);
            }
        }
        println!(
            "lean {lean}: {:?}, foot − hip x in [{:.3}, {:.3}] m, max stance joint torque {tau_max:.2} N·m",
            plan.report.status,
            offsets.iter().cloned().fold(f64::INFINITY, f64::min),
            offsets.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        );
        assert_eq!(plan.report.status, ScpStatus::Converged, "lean {lean}: {:?}", plan.report);
        assert!(plan.report.max_cone_use <= 1.0 + 1e-6, "{:?}", plan.report);
        let mean = offsets.iter().sum::<f64>() / offsets.len() as f64;
        (shift, mean, tau_max)
    };
    let (s0, mean0, tau0) = run(0.0);
    let (s1, mean1, tau1) = run(1.0);
    assert_eq!(s0, 0.0);
    assert!((s1 + height * deg.to_radians().tan()).abs() < 1e-12, "shift {s1}");
    // stance feet sit about the hip ± half a stride: the mean moves by the shift (stride 0.15 m/s
    // over a period, 2 cm tolerance for the COM's motion within the horizon)
    assert!((mean1 - mean0 - s1).abs() < 0.02, "mean foot offset {mean0} → {mean1}, shift {s1}");
    assert!(tau1 < 0.7 * tau0, "leaned stance torque {tau1} N·m vs {tau0} N·m unleaned");
}
