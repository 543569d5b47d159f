//! Open-loop trajectory optimisation to convergence.

use crate::error::CollocError;
use crate::plan::Plan;
use crate::problem::Problem;
use crate::settings::{ProblemSettings, ScpSettings};
use hrom::{Model, State};
use std::time::Instant;

/// Open-loop planner: one transcription solved by SCP until converged (or a cap).
///
/// `new` allocates the transcription workspace and the Clarabel pattern for `knots` knots;
/// `plan` reuses it.
pub struct Planner {
    problem: Problem,
}

impl Planner {
    /// Validates the settings and builds the workspace.
    pub fn new(model: Model, problem: ProblemSettings, scp: ScpSettings) -> Result<Self, CollocError> {
        Ok(Self { problem: Problem::new(model, problem, scp)? })
    }

    /// Problem settings in use.
    pub fn settings(&self) -> &ProblemSettings {
        &self.problem.ps
    }

    /// Plans from `x0` at time `t0` (s) with a cold start from the reference. Errors only for bad
    /// input (non-finite `x0`/`t0`); solver trouble is reported in `plan.report.status`.
    pub fn plan(&mut self, t0: f64, x0: &State) -> Result<Plan, CollocError> {
        let start = Instant::now();
        let p = &mut self.problem;
        p.set_horizon(t0, x0)?;
        p.cold_start();
        let mut r = p.scp.trust_init;
        let rep = crate::scp::run(p, p.scp.max_iterations, &mut r);
        let mut plan = Plan::with_knots(p.n);
        crate::scp::write_plan(p, &mut plan, rep);
        plan.report.solve_time_s = start.elapsed().as_secs_f64();
        Ok(plan)
    }
}
