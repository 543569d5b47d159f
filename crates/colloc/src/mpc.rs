//! Receding-horizon control: the transcription re-solved each tick from the state estimate,
//! warm-started from the previous plan shifted in time, with a bounded number of SCP iterations.

use crate::error::CollocError;
use crate::plan::{Plan, PlanSample};
use crate::scp::Scp;
use crate::settings::{MpcSettings, ScpSettings};
use hrom::{Model, State};
use std::time::Instant;

/// A foot's own ground, where it is not the planning plane: a point on it and its unit normal
/// (planning frame, m).
pub type FootGround = Option<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>)>;

/// Receding-horizon planner for the closed loop.
///
/// `new` allocates everything (transcription buffers, two plans) and builds the QP structures of
/// every contact pattern of a gait period with their Clarabel workspaces; ticks only update them
/// in place. A tick allocates nothing in this crate (see the allocation test for Clarabel's
/// share).
pub struct Mpc {
    scp: Scp,
    plan: Plan,
    prev: Plan,
    has_prev: bool,
    settings: MpcSettings,
    /// SCP settings of a warm tick: `settings.scp`.
    warm: ScpSettings,
    /// SCP settings of a cold-start tick: `cold_start_iterations`, second-order correction and
    /// `cold_start_qp_tol`, the rest as `warm`.
    cold: ScpSettings,
    ticks: u64,
    radius: f64,
}

// the closed loop moves the MPC to its worker thread
const _: fn() = || {
    fn send<T: Send>() {}
    send::<Mpc>();
};

impl Mpc {
    /// Validates the settings and builds the workspace.
    pub fn new(model: Model, settings: MpcSettings) -> Result<Self, CollocError> {
        settings.validate()?;
        let warm = settings.scp;
        let cold = ScpSettings {
            max_iterations: settings.cold_start_iterations,
            second_order_correction: true,
            qp_tol: settings.cold_start_qp_tol,
            ..warm
        };
        let mut scp = Scp::new(model, settings.problem, &warm)?;
        // every contact-pattern structure of one gait period (and a knot step more), so that no
        // tick pays for a Clarabel set-up
        scp.prebuild_structures(settings.problem.gait.period + settings.problem.h());
        let n = settings.problem.knots;
        Ok(Self {
            scp,
            plan: Plan::with_knots(n),
            prev: Plan::with_knots(n),
            has_prev: false,
            radius: warm.trust_init,
            settings,
            warm,
            cold,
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
        self.scp.hz.set_slope(slope_rad)
    }

    /// Plans in a frame whose gravity is `g_s` (m/s², the planning frame's: the estimate's
    /// gravity in Ŝ, lateral part included — [`crate::settings::ProblemSettings::lateral_gravity`])
    /// from the next tick on; its slope angle θ = atan2(−g_x, −g_z) sets the slope-dependent
    /// references as [`Mpc::set_slope`] does. Values only. Errors (and keeps the old gravity) for
    /// a non-finite vector or one whose magnitude is not within [0.5, 1.5] g.
    pub fn set_gravity(&mut self, g_s: &nalgebra::Vector3<f64>) -> Result<(), CollocError> {
        self.scp.hz.set_gravity(g_s)
    }

    /// The ground normal under each foot in the planning frame (unit vectors, legs FR, FL, HR,
    /// HL) — the axes of the feet's friction cones from the next tick on when
    /// `ProblemSettings::local_cones` is on (ignored otherwise). Values only. Errors, keeping the
    /// old normals, for a non-finite or zero vector.
    pub fn set_foot_normals(
        &mut self,
        normals: &[nalgebra::Vector3<f64>; hrom::N_LEGS],
    ) -> Result<(), CollocError> {
        let mut unit = [nalgebra::Vector3::z(); hrom::N_LEGS];
        for (leg, (u, n)) in unit.iter_mut().zip(normals).enumerate() {
            let len = n.norm();
            if !len.is_finite() || len < 1e-9 {
                return Err(CollocError::NonFinite { field: "foot normal", index: leg });
            }
            *u = n / len;
        }
        self.scp.hz.foot_normal = unit;
        Ok(())
    }

    /// Each foot's own ground (a point on it and its normal, planning frame), where it is not
    /// the planning frame's plane z = 0: the foot's next landing is put on it (`None`: on z = 0).
    /// A foot that has stepped onto another facet then lands on that facet, not below it. Values
    /// only; a non-finite entry errors and keeps the old grounds.
    pub fn set_foot_grounds(&mut self, grounds: &[FootGround; hrom::N_LEGS]) -> Result<(), CollocError> {
        for (leg, g) in grounds.iter().enumerate() {
            if let Some((q, n)) = g {
                if !q.iter().chain(n.iter()).all(|v| v.is_finite()) {
                    return Err(CollocError::NonFinite { field: "foot ground", index: leg });
                }
            }
        }
        self.scp.hz.foot_ground = *grounds;
        Ok(())
    }

    /// Plans with friction coefficient `mu` (μ_plan, –) from the next tick on: the friction
    /// cones' `μ` entries are rewritten in place, no QP structure is rebuilt — the closed loop's
    /// online friction adaptation. Errors (and keeps the old μ) for a value outside (0, 10].
    pub fn set_mu(&mut self, mu: f64) -> Result<(), CollocError> {
        if !(mu > 0.0 && mu <= 10.0) {
            return Err(CollocError::OutOfRange { field: "mu", value: mu, allowed: "(0, 10]" });
        }
        self.scp.hz.ps.mu = mu;
        self.settings.problem.mu = mu;
        Ok(())
    }

    /// Plans with thrust limit `‖u_T‖ ≤ thrust_max` (N) from the next tick on — a thrust fault
    /// the controller knows of. Values only (the thrust cones' right-hand sides). A planner built
    /// without thrust (T_max = 0) keeps it off; with thrust the limit must stay in (0, 1e4]:
    /// thrust as a decision is part of the QP structure. Errors keep the old limit.
    pub fn set_thrust_max(&mut self, thrust_max: f64) -> Result<(), CollocError> {
        if self.scp.hz.ps.thrust_max <= 0.0 {
            return Err(CollocError::OutOfRange {
                field: "thrust_max",
                value: thrust_max,
                allowed: "none: the planner was built without thrust",
            });
        }
        if !(thrust_max > 0.0 && thrust_max <= 1e4) {
            return Err(CollocError::OutOfRange {
                field: "thrust_max",
                value: thrust_max,
                allowed: "(0, 1e4] N",
            });
        }
        self.scp.hz.ps.thrust_max = thrust_max;
        self.settings.problem.thrust_max = thrust_max;
        Ok(())
    }

    /// The friction coefficient the MPC plans with, μ_plan (–).
    pub fn mu(&self) -> f64 {
        self.scp.hz.ps.mu
    }

    /// The thrust limit the MPC plans with (N).
    pub fn thrust_max(&self) -> f64 {
        self.scp.hz.ps.thrust_max
    }

    /// The slope the MPC plans on (rad).
    pub fn slope(&self) -> f64 {
        self.scp.hz.model.slope()
    }

    /// Forgets the previous plan (the next tick cold-starts).
    pub fn reset(&mut self) {
        self.has_prev = false;
    }

    /// QP structures (Clarabel set-ups) built so far, including those built by `new` for every
    /// contact pattern of one gait period; a count that grows during a run means ticks paid
    /// for a set-up (a start time outside the prebuilt set).
    pub fn structures_built(&self) -> u64 {
        self.scp.tr.structures().built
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
        let p = &mut self.scp;
        p.set_horizon(t, x_est)?;
        let settings = if self.has_prev {
            std::mem::swap(&mut self.plan, &mut self.prev);
            p.hz.warm_start_from(&self.prev, &mut p.it);
            &self.warm
        } else {
            p.hz.cold_start(&mut p.it);
            self.radius = self.cold.trust_init;
            // a cold start iterates to (near) convergence once, with second-order correction and
            // accurate QP solves
            &self.cold
        };
        // the trust radius carries over between ticks (the warm start is close to the last plan)
        let mut r = self.radius.clamp(settings.trust_min, settings.trust_max);
        let rep = p.run(settings, &mut r);
        self.radius = r;
        p.write_plan(&mut self.plan, rep);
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

#[cfg(test)]
mod tests {
    use crate::scp::tests::full_mpc;
    use hrom::layout::standing_state;
    use hrom::{Model, Params};

    /// An MPC prebuilds one gait period of structures; ticking through two periods at the closed
    /// loop's 50 Hz builds none (trot and crawl, full transcription).
    #[test]
    fn ticks_build_no_structures() {
        let pr = Params::husky();
        for gait in [crate::GaitSchedule::trot(), crate::GaitSchedule::crawl()] {
            let model = Model::new(pr, 0.5).unwrap();
            let mut s = full_mpc();
            s.problem.gait = gait;
            let mut mpc = super::Mpc::new(model, s).unwrap();
            let pre = mpc.structures_built();
            assert!(pre >= 2);
            let x =
                standing_state(&nalgebra::Vector3::new(0.0, 0.0, pr.nominal_leg_length), pr.nominal_height());
            let p = &mut mpc.scp;
            let ticks = (2.0 * gait.period / 0.02) as usize;
            for i in 0..ticks {
                assert!(!p.set_horizon(0.02 * i as f64, &x).unwrap(), "tick {i} built a structure");
            }
            assert_eq!(p.tr.structures().built, pre);
            println!("period {} s: {pre} structures", gait.period);
        }
    }
}
