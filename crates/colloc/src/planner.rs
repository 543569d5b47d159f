//! Open-loop trajectory optimisation to convergence.

use crate::error::CollocError;
use crate::plan::Plan;
use crate::scp::Scp;
use crate::settings::{ProblemSettings, ScpSettings};
use hrom::{Model, State};
use std::time::Instant;

/// Open-loop planner: one transcription solved by SCP until converged (or a cap).
///
/// `new` allocates the transcription workspace; `plan` builds the QP structure of its horizon on
/// first use and reuses it.
pub struct Planner {
    scp: Scp,
    settings: ScpSettings,
}

impl Planner {
    /// Validates the settings and builds the workspace.
    pub fn new(model: Model, problem: ProblemSettings, scp: ScpSettings) -> Result<Self, CollocError> {
        Ok(Self { scp: Scp::new(model, problem, &scp)?, settings: scp })
    }

    /// Problem settings in use.
    pub fn settings(&self) -> &ProblemSettings {
        &self.scp.hz.ps
    }

    /// Plans from `x0` at time `t0` (s) with a cold start from the reference. Errors only for bad
    /// input (non-finite `x0`/`t0`); solver trouble is reported in `plan.report.status`.
    pub fn plan(&mut self, t0: f64, x0: &State) -> Result<Plan, CollocError> {
        let start = Instant::now();
        let p = &mut self.scp;
        p.set_horizon(t0, x0)?;
        p.hz.cold_start(&mut p.it);
        let mut r = self.settings.trust_init;
        let rep = p.run(&self.settings, &mut r);
        let mut plan = Plan::with_knots(p.hz.n);
        p.write_plan(&mut plan, rep);
        plan.report.solve_time_s = start.elapsed().as_secs_f64();
        Ok(plan)
    }
}
