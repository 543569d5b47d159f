//! The active plan on the robot: a fixed-capacity copy of the MPC's latest knots, sampled every
//! millisecond with the planner's own interpolant ([`hrom::interp`]) — so the firmware needs no
//! heap and the legs see the reference the planner computed, to the bit.
use crate::error::OnboardError;
use crate::leg_control::PlanReference;
use hrom::kinematics::KneeLeg;
use hrom::{Input, Params, State, N_LEGS};

/// Most knots an [`ActivePlan`] holds. The MPC's default horizon has 9; the limit bounds the
/// firmware's memory (≈ 0.9 kB per knot: 32 knots ≈ 28 kB).
pub const MAX_KNOTS: usize = 32;

/// Periodic contact schedule of the gait the plan follows (the `colloc::GaitSchedule` data):
/// leg phase `ψ_i(t) = frac(t / period − phase_offset_i)`, stance while `ψ_i < duty_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSchedule {
    /// Gait period (s).
    pub period: f64,
    /// Stance fraction of the period per leg (–), in (0, 1].
    pub duty: [f64; N_LEGS],
    /// Phase at which each leg touches down (–), in [0, 1).
    pub phase_offset: [f64; N_LEGS],
}

impl ContactSchedule {
    /// All four feet down all the time (standing).
    pub const STAND: Self = Self { period: 1.0, duty: [1.0; N_LEGS], phase_offset: [0.0; N_LEGS] };

    /// Stance progress of leg `leg` at time `t`: `Some(s)` with `s ∈ [0, 1)` from touchdown to
    /// lift-off while in stance (`Some(0.5)` for a leg always down), `None` in swing.
    pub fn stance_progress(&self, leg: usize, t: f64) -> Option<f64> {
        if self.duty[leg] >= 1.0 {
            return Some(0.5);
        }
        let a = t / self.period - self.phase_offset[leg];
        let psi = a - libm::floor(a);
        (psi < self.duty[leg]).then(|| psi / self.duty[leg])
    }
}

/// A plan's knots in fixed-size storage: times, states, Hermite slopes `f_k = f_ROM(x_k, u_k)`,
/// inputs, and the contact flags of each interval. Sized by [`MAX_KNOTS`]; nothing allocates.
#[derive(Debug, Clone)]
pub struct ActivePlan {
    n: usize,
    t: [f64; MAX_KNOTS],
    x: [State; MAX_KNOTS],
    xdot: [State; MAX_KNOTS],
    u: [Input; MAX_KNOTS],
    stance: [[bool; N_LEGS]; MAX_KNOTS],
    /// The gait schedule behind the plan (contact inference).
    pub schedule: ContactSchedule,
    /// Planning frame's slope θ̂ the plan was made on (rad).
    pub slope: f64,
}

/// Borrowed knots of a plan, as the planner holds them (`t.len()` knots, `stance` one entry per
/// interval).
#[derive(Debug, Clone, Copy)]
pub struct Knots<'a> {
    /// Knot times (s), increasing.
    pub t: &'a [f64],
    /// Knot states.
    pub x: &'a [State],
    /// Hermite slopes at the knots.
    pub xdot: &'a [State],
    /// Knot inputs.
    pub u: &'a [Input],
    /// Contact per interval (true = stance).
    pub stance: &'a [[bool; N_LEGS]],
}

impl Default for ActivePlan {
    fn default() -> Self {
        Self {
            n: 0,
            t: [0.0; MAX_KNOTS],
            x: [State::zeros(); MAX_KNOTS],
            xdot: [State::zeros(); MAX_KNOTS],
            u: [Input::zeros(); MAX_KNOTS],
            stance: [[true; N_LEGS]; MAX_KNOTS],
            schedule: ContactSchedule::STAND,
            slope: 0.0,
        }
    }
}

impl ActivePlan {
    /// Number of knots held (0: no plan yet).
    pub fn knots(&self) -> usize {
        self.n
    }

    /// Replaces the plan by `k` (copied into the fixed buffers). Errors, and keeps the previous
    /// plan, for fewer than 2 or more than [`MAX_KNOTS`] knots, mismatched lengths, times that do
    /// not increase, or non-finite values.
    pub fn load(&mut self, k: &Knots<'_>, schedule: ContactSchedule, slope: f64) -> Result<(), OnboardError> {
        let n = k.t.len();
        if n < 2 {
            return Err(OnboardError::Plan { reason: "fewer than two knots" });
        }
        if n > MAX_KNOTS {
            return Err(OnboardError::Plan { reason: "more knots than the onboard buffer holds" });
        }
        if k.x.len() != n || k.xdot.len() != n || k.u.len() != n || k.stance.len() + 1 != n {
            return Err(OnboardError::Plan { reason: "knot arrays of different lengths" });
        }
        if !k.t.iter().all(|v| v.is_finite()) || k.t.windows(2).any(|w| w[1] <= w[0]) {
            return Err(OnboardError::Plan { reason: "knot times not increasing" });
        }
        let finite = |v: &[State]| v.iter().all(|x| x.iter().all(|e| e.is_finite()));
        if !finite(k.x) || !finite(k.xdot) || !k.u.iter().all(|u| u.iter().all(|e| e.is_finite())) {
            return Err(OnboardError::Plan { reason: "non-finite knot values" });
        }
        self.n = n;
        self.t[..n].copy_from_slice(k.t);
        self.x[..n].copy_from_slice(k.x);
        self.xdot[..n].copy_from_slice(k.xdot);
        self.u[..n].copy_from_slice(k.u);
        self.stance[..n - 1].copy_from_slice(k.stance);
        self.schedule = schedule;
        self.slope = slope;
        Ok(())
    }

    /// State, input and contact flags at time `t` (clamped to the horizon), as
    /// `colloc::Plan::sample` computes them. `None` without a plan.
    pub fn sample(&self, t: f64, x: &mut State, u: &mut Input) -> Option<[bool; N_LEGS]> {
        if self.n < 2 {
            return None;
        }
        let times = &self.t[..self.n];
        let (k, s) = hrom::interp::locate(times, t);
        let knot = |i: usize| hrom::interp::Knot { x: &self.x[i], xdot: &self.xdot[i], u: &self.u[i] };
        hrom::interp::sample(knot(k), knot(k + 1), times[k + 1] - times[k], s, x, u);
        Some(self.stance[k])
    }

    /// The leg reference at time `t`: the sample with its leg coordinates clamped to the joint box
    /// and the knee's reach ([`KneeLeg::clamp_to_joint_box`]), thrust zeroed if `thrust_on` is
    /// false. `None` without a plan.
    pub fn reference(&self, t: f64, params: &Params, thrust_on: bool) -> Option<PlanReference> {
        let (mut x, mut u) = (State::zeros(), Input::zeros());
        let stance = self.sample(t, &mut x, &mut u)?;
        KneeLeg::from_params(params).clamp_to_joint_box(&mut x, params);
        let mut r = PlanReference::from_hrom(&x, &u, stance);
        if !thrust_on {
            r.thrust = nalgebra::Vector3::zeros();
        }
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stance_progress_follows_the_phase() {
        let trot = ContactSchedule { period: 0.5, duty: [0.5; 4], phase_offset: [0.0, 0.5, 0.5, 0.0] };
        assert_eq!(trot.stance_progress(0, 0.0), Some(0.0));
        assert!((trot.stance_progress(0, 0.125).unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(trot.stance_progress(0, 0.3), None);
        assert!(trot.stance_progress(1, 0.3).is_some());
        assert_eq!(ContactSchedule::STAND.stance_progress(2, 7.3), Some(0.5));
    }

    #[test]
    fn bad_plans_are_refused_and_the_old_one_kept() {
        let mut p = ActivePlan::default();
        let x = [State::zeros(); 3];
        let u = [Input::zeros(); 3];
        let st = [[true; 4]; 2];
        let good = Knots { t: &[0.0, 0.1, 0.2], x: &x, xdot: &x, u: &u, stance: &st };
        p.load(&good, ContactSchedule::STAND, 0.0).unwrap();
        let bad = Knots { t: &[0.0, 0.2, 0.1], ..good };
        assert!(matches!(p.load(&bad, ContactSchedule::STAND, 0.0), Err(OnboardError::Plan { .. })));
        assert_eq!(p.knots(), 3);
        let mut xn = x;
        xn[1][0] = f64::NAN;
        let bad = Knots { x: &xn, ..good };
        assert!(p.load(&bad, ContactSchedule::STAND, 0.0).is_err());
        let short = Knots { t: &[0.0], x: &x[..1], xdot: &x[..1], u: &u[..1], stance: &st[..0] };
        assert!(p.load(&short, ContactSchedule::STAND, 0.0).is_err());
    }
}
