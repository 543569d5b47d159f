//! Bad input is an error naming the field; a failed QP is a status, never a panic.

use colloc::{CollocError, GaitSchedule, Mpc, MpcSettings, Planner, ProblemSettings, ScpSettings, ScpStatus};
use hrom::layout::standing_state;
use hrom::{Model, Params, State};
use nalgebra::Vector3;

fn model() -> Model {
    Model::new(Params::husky(), 0.5).unwrap()
}

fn x0() -> State {
    let p = Params::husky();
    standing_state(&Vector3::new(0.0, 0.0, 0.3), p.nominal_height())
}

fn field(e: CollocError) -> &'static str {
    match e {
        CollocError::OutOfRange { field, .. }
        | CollocError::NonFinite { field, .. }
        | CollocError::InconsistentGait { field, .. } => field,
        other => panic!("unexpected {other:?}"),
    }
}

fn planner_err(ps: ProblemSettings) -> &'static str {
    field(Planner::new(model(), ps, ScpSettings::default()).err().expect("must fail"))
}

#[test]
fn too_few_knots() {
    let ps = ProblemSettings { knots: 1, ..Default::default() };
    assert_eq!(planner_err(ps), "knots");
}

#[test]
fn non_positive_step() {
    let mut ps = ProblemSettings::default();
    ps.gait.period = -0.5;
    assert_eq!(planner_err(ps), "h");
    let mut ps = ProblemSettings::default();
    ps.gait.period = 0.0;
    assert_eq!(planner_err(ps), "h");
    let ps = ProblemSettings { intervals_per_period: 0, ..Default::default() };
    assert_eq!(planner_err(ps), "intervals_per_period");
}

#[test]
fn bad_friction_and_thrust() {
    for mu in [0.0, -0.3, f64::NAN] {
        let ps = ProblemSettings { mu, ..Default::default() };
        assert_eq!(planner_err(ps), "mu");
    }
    let ps = ProblemSettings { thrust_max: -1.0, ..Default::default() };
    assert_eq!(planner_err(ps), "thrust_max");
}

#[test]
fn inconsistent_gait() {
    let mut ps = ProblemSettings::default();
    ps.gait.phase_offset[1] = 0.3; // touchdown between knots of a 16-interval grid
    assert_eq!(planner_err(ps), "gait.phase_offset[1]");
    let mut ps = ProblemSettings::default();
    ps.gait.duty[2] = 0.0;
    assert_eq!(planner_err(ps), "gait.duty[2]");
    let ps = ProblemSettings { gait: GaitSchedule::crawl(), intervals_per_period: 6, ..Default::default() }; // crawl lifts off at 3/4 of the period: not on a 6-grid
    assert_eq!(planner_err(ps), "gait.duty[0]");
}

#[test]
fn nan_initial_state() {
    let mut pl = Planner::new(model(), ProblemSettings::default(), ScpSettings::default()).unwrap();
    let mut x = x0();
    x[30] = f64::NAN;
    assert_eq!(field(pl.plan(0.0, &x).err().unwrap()), "x0");
    let mut mpc = Mpc::new(model(), MpcSettings::default()).unwrap();
    assert_eq!(field(mpc.tick(0.0, &x).err().unwrap()), "x0");
    assert_eq!(field(mpc.tick(f64::NAN, &x0()).err().unwrap()), "t0");
}

#[test]
fn bad_scp_settings() {
    let scp = ScpSettings { shrink: 1.5, ..Default::default() };
    let e = Planner::new(model(), ProblemSettings::default(), scp).err().unwrap();
    assert_eq!(field(e), "scp.shrink");
}

/// Clarabel capped at one interior-point iteration cannot solve: the planner reports
/// `QpFailed` with the (initial-guess) plan instead of panicking.
#[test]
fn failed_qp_is_a_status() {
    let scp = ScpSettings { qp_max_iter: 1, ..Default::default() };
    let ps = ProblemSettings { knots: 5, ..Default::default() };
    let mut pl = Planner::new(model(), ps, scp).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    assert_eq!(plan.report.status, ScpStatus::QpFailed);
    assert_eq!(plan.x.len(), 5);
    assert!(plan.x.iter().all(|x| x.iter().all(|v| v.is_finite())));
}

/// Two identical runs are bit-identical.
#[test]
fn deterministic() {
    let ps = ProblemSettings { knots: 5, ..Default::default() };
    let run = || {
        let mut pl = Planner::new(model(), ps, ScpSettings::default()).unwrap();
        pl.plan(0.0, &x0()).unwrap()
    };
    let (a, b) = (run(), run());
    for (xa, xb) in a.x.iter().zip(&b.x) {
        for (p, q) in xa.iter().zip(xb.iter()) {
            assert_eq!(p.to_bits(), q.to_bits());
        }
    }
}

/// Sampling a plan: knots are reproduced, R stays on SO(3), contact follows the gait.
#[test]
fn plan_sampling() {
    let ps = ProblemSettings { knots: 9, intervals_per_period: 8, ..Default::default() };
    let mut pl = Planner::new(model(), ps, ScpSettings::default()).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    let mut s = colloc::PlanSample::default();
    for k in 0..plan.knots() {
        plan.sample(plan.t[k], &mut s);
        assert!((s.x - plan.x[k]).amax() < 1e-9);
        assert!((s.u - plan.u[k]).amax() < 1e-12);
    }
    plan.sample(0.1, &mut s);
    let r = hrom::layout::rotation(&s.x);
    assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-12);
    assert_eq!(s.stance, [true, false, false, true]);
    plan.sample(0.3, &mut s);
    assert_eq!(s.stance, [false, true, true, false]);
}

/// A crawl (one leg in swing at a time) on 30° also converges: the gait is data.
#[test]
fn crawl_plan_converges() {
    let ps = ProblemSettings {
        gait: GaitSchedule::crawl(),
        knots: 9,
        intervals_per_period: 8,
        ..Default::default()
    };
    let m = Model::new(Params::husky(), 30f64.to_radians()).unwrap();
    let mut pl = Planner::new(m, ps, ScpSettings::default()).unwrap();
    let plan = pl.plan(0.0, &x0()).unwrap();
    println!("crawl 30°: {:?}", plan.report);
    assert_eq!(plan.report.status, ScpStatus::Converged, "{:?}", plan.report);
    assert!(plan.report.max_cone_use <= 1.0 + 1e-6);
}
