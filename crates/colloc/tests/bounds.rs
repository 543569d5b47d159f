//! The largest horizon on the finest grid that `colloc::bounds` accepts also runs. (An
//! integration test, not a unit test of `bounds`: the planner it needs would close an import
//! cycle bounds -> planner -> scp -> horizon -> settings -> bounds, see `module_graph.rs`.)
use colloc::bounds::{INTERVALS_PER_PERIOD_MAX, KNOTS_MAX, QP_ITERATIONS_MAX};
use colloc::{Formulation, Planner, ProblemSettings, ScpSettings};

/// The largest horizon on the finest grid is not only accepted but runs (torso, one SCP
/// iteration: about 0.3 s here).
#[test]
fn largest_horizon_runs() {
    let p = hrom::Params::husky();
    let model = hrom::Model::new(p, 0.5).unwrap();
    let ps = ProblemSettings {
        knots: KNOTS_MAX,
        intervals_per_period: INTERVALS_PER_PERIOD_MAX,
        formulation: Formulation::torso(),
        ..Default::default()
    };
    let scp = ScpSettings { max_iterations: 1, qp_max_iter: QP_ITERATIONS_MAX, ..Default::default() };
    let mut planner = Planner::new(model, ps, scp).unwrap();
    let x0 = hrom::layout::standing_state(
        &nalgebra::Vector3::new(0.0, 0.0, p.nominal_leg_length),
        p.nominal_height(),
    );
    let plan = planner.plan(0.0, &x0).unwrap();
    assert_eq!(plan.knots(), KNOTS_MAX);
    assert_eq!(plan.report.scp_iterations, 1);
}
