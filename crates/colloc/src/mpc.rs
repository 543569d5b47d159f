//! Receding-horizon control: the transcription re-solved each tick from the state estimate,
//! warm-started from the previous plan shifted in time, with a bounded number of SCP iterations.

use crate::error::CollocError;
use crate::plan::{Plan, PlanSample};
use crate::problem::Problem;
use crate::settings::MpcSettings;
use hrom::kinematics::leg_ik;
use hrom::layout;
use hrom::{Model, State, N_LEGS};
use std::time::Instant;

/// Receding-horizon planner for the closed loop.
///
/// `new` allocates everything (transcription buffers, QP pattern, two plans); the Clarabel
/// solver is built on the first tick and then only updated in place. A tick allocates nothing
/// in this crate (see the allocation test for Clarabel's share).
pub struct Mpc {
    problem: Problem,
    plan: Plan,
    prev: Plan,
    has_prev: bool,
    settings: MpcSettings,
    ticks: u64,
    radius: f64,
}

impl Mpc {
    /// Validates the settings and builds the workspace.
    pub fn new(model: Model, settings: MpcSettings) -> Result<Self, CollocError> {
        settings.validate()?;
        let mut problem = Problem::new(model, settings.problem, settings.scp)?;
        // every contact-pattern structure of one gait period (and a knot step more), so that no
        // tick pays for a Clarabel set-up
        problem.prebuild_structures(settings.problem.gait.period + settings.problem.h());
        let n = problem.n;
        Ok(Self {
            problem,
            plan: Plan::with_knots(n),
            prev: Plan::with_knots(n),
            has_prev: false,
            radius: settings.scp.trust_init,
            settings,
            ticks: 0,
        })
    }

    /// Settings in use.
    pub fn settings(&self) -> &MpcSettings {
        &self.settings
    }

    /// Plans on a slope of `slope_rad` (rad, [0, π]) from the next tick on: the closed loop's
    /// estimate θ̂ of the ground it stands on (the plan's frame is the estimated slope frame Ŝ).
    /// Changes values only (gravity, the lean shift), never a QP structure; the warm start keeps
    /// the previous plan. Errors (and keeps the old slope) for an angle outside [0, π].
    pub fn set_slope(&mut self, slope_rad: f64) -> Result<(), CollocError> {
        self.problem.set_slope(slope_rad)
    }

    /// The slope the MPC plans on (rad).
    pub fn slope(&self) -> f64 {
        self.problem.model.slope()
    }

    /// Forgets the previous plan (the next tick cold-starts).
    pub fn reset(&mut self) {
        self.has_prev = false;
    }

    /// QP structures (Clarabel set-ups) built so far, including those built by `new` for every
    /// contact pattern of one gait period; a count that grows during a run means ticks paid
    /// for a set-up (a start time outside the prebuilt set).
    pub fn structures_built(&self) -> u64 {
        self.problem.structures_built
    }

    #[cfg(test)]
    pub(crate) fn problem_mut(&mut self) -> &mut Problem {
        &mut self.problem
    }

    /// Number of ticks run.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// One MPC tick at time `t` (s) from the estimate `x_est`: warm start from the previous plan
    /// shifted in time, at most `settings.scp.max_iterations` SCP iterations (the first tick
    /// cold-starts and runs up to `settings.cold_start_iterations`), returns the new plan (also
    /// kept in [`Self::plan`]). Errors only for non-finite input; solver trouble is a status.
    pub fn tick(&mut self, t: f64, x_est: &State) -> Result<&Plan, CollocError> {
        let start = Instant::now();
        let p = &mut self.problem;
        p.set_horizon(t, x_est)?;
        let warm = self.has_prev;
        if warm {
            std::mem::swap(&mut self.plan, &mut self.prev);
            let mut s = PlanSample::default();
            let end = self.prev.end_time();
            for k in 0..p.n {
                let tk = p.t[k];
                if tk <= end {
                    self.prev.sample(tk, &mut s);
                    p.set_iterate(k, &s.x, &s.u);
                } else {
                    // Beyond the previous horizon: the gait is periodic, so take the previous
                    // plan one period earlier (same contact phase) and move the body up the
                    // slope by the reference speed times the period; legs by IK to the targets.
                    let period = p.ps.gait.period;
                    let back = ((tk - end) / period).ceil() * period;
                    self.prev.sample(tk - back, &mut s);
                    let mut x = s.x;
                    let pos =
                        layout::position(&x) + nalgebra::Vector3::new(p.ps.reference.speed * back, 0.0, 0.0);
                    layout::set_position(&mut x, &pos);
                    for leg in 0..N_LEGS {
                        let rel = layout::rotation(&x).transpose() * (p.target[k][leg] - pos);
                        if let Ok(q) = leg_ik(&p.model.params, leg, &rel) {
                            layout::set_leg_q(&mut x, leg, &q);
                        }
                    }
                    p.set_iterate(k, &x, &s.u);
                }
            }
        } else {
            p.cold_start();
            self.radius = p.scp.trust_init;
        }
        // the trust radius carries over between ticks (the warm start is close to the last plan)
        let mut r = self.radius.clamp(p.scp.trust_min, p.scp.trust_max);
        let rep = if warm {
            p.qp.set_tol(p.scp.qp_tol);
            crate::scp::run(p, p.scp.max_iterations, &mut r)
        } else {
            // cold start: iterate to (near) convergence once, with second-order correction and
            // accurate QP solves
            p.qp.set_tol(self.settings.cold_start_qp_tol);
            let tick_scp = p.scp;
            p.scp.second_order_correction = true;
            let rep = crate::scp::run(p, self.settings.cold_start_iterations, &mut r);
            p.scp = tick_scp;
            rep
        };
        self.radius = r;
        crate::scp::write_plan(p, &mut self.plan, rep);
        self.plan.report.solve_time_s = start.elapsed().as_secs_f64();
        self.has_prev = true;
        self.ticks += 1;
        Ok(&self.plan)
    }

    /// The latest plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Samples the latest plan at `t` (clamped to its horizon): planned state, input (u_L, u_g
    /// per leg, u_T) and contact schedule.
    pub fn sample(&self, t: f64, out: &mut PlanSample) {
        self.plan.sample(t, out)
    }
}
