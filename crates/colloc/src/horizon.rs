//! Horizon and schedule data of a transcription: knot times on the gait-aligned grid, which
//! feet may carry force at each knot, foot targets (touchdown points and swing reference), the
//! body reference, and initial guesses.

use crate::error::{check_finite, CollocError};
use crate::gait::swing_reference;
use crate::problem::{var_x, Problem};
use crate::transcription::NT;
use hrom::kinematics::{foot_position, leg_ik};
use hrom::layout;
use hrom::{Input, State, NU, N_LEGS};
use nalgebra::{Matrix3, Vector3};

impl Problem {
    /// Sets knot times from `t0` (first interval shortened to reach the knot grid), the schedule
    /// data (force flags, foot targets) and the reference, for initial state `x0`.
    pub fn set_horizon(&mut self, t0: f64, x0: &State) -> Result<(), CollocError> {
        check_finite("x0", x0.as_slice())?;
        check_finite("t0", &[t0])?;
        let n = self.n;
        let g = self.ps.gait;
        self.x0 = *x0;
        self.set_force_flags(t0);
        self.last_structure_built =
            if self.torso.is_some() { self.torso_select_structure() } else { self.select_structure() };
        let stance_int = |leg: usize, k: usize, t: &[f64]| g.in_stance(leg, 0.5 * (t[k] + t[k + 1]));
        let p = self.model.params;
        let p0 = layout::position(x0);
        let rf = self.ps.reference;
        let v = rf.speed;
        let shift = rf.lean_shift(self.model.slope(), &p);
        let landing = |leg: usize, t_td: f64| -> Vector3<f64> {
            let tc = t_td + 0.5 * g.stance_duration(leg) - t0;
            let lh = p.hip_offset[leg];
            Vector3::new(p0.x + v * tc + lh.x + shift, p0.y + lh.y, 0.0)
        };
        for leg in 0..N_LEGS {
            let foot0 = foot_position(&p, x0, leg);
            let s0 = stance_int(leg, 0, &self.t);
            let mut stance_point = foot0;
            let mut swing_start = (foot0, if s0 { 0.0 } else { g.swing_progress(leg, t0) });
            self.target[0][leg] = foot0;
            for k in 1..n {
                let prev = stance_int(leg, k - 1, &self.t);
                let next = k + 1 < n && stance_int(leg, k, &self.t);
                let tk = self.t[k];
                if prev {
                    self.target[k][leg] = stance_point;
                    if !next {
                        swing_start = (stance_point, 0.0);
                    }
                } else if next {
                    stance_point = landing(leg, tk);
                    self.target[k][leg] = stance_point;
                } else {
                    let t_td = g.next_touchdown(leg, tk);
                    let land = landing(leg, t_td);
                    self.target[k][leg] = swing_reference(
                        &swing_start.0,
                        swing_start.1,
                        &land,
                        g.swing_progress(leg, tk),
                        g.swing_apex,
                    );
                }
            }
        }
        // reference states
        for k in 0..n {
            let mut xr = State::zeros();
            let q = Vector3::from(rf.leaned_posture(self.model.slope(), &p));
            for leg in 0..N_LEGS {
                layout::set_leg_q(&mut xr, leg, &q);
            }
            layout::set_rotation(&mut xr, &Matrix3::identity());
            layout::set_position(&mut xr, &Vector3::new(p0.x + v * (self.t[k] - t0), p0.y, rf.height));
            layout::set_velocity(&mut xr, &Vector3::new(v, 0.0, 0.0));
            self.xref[k] = xr;
        }
        if self.torso.is_some() {
            self.torso_set_horizon();
            return Ok(());
        }
        // P diagonal
        for k in 0..n {
            for i in 0..NT {
                self.qp.p_diag[var_x(k) + i] = 2.0 * self.w[k] * self.qdiag[i];
            }
            let base = NT * n + NU * k;
            for i in 0..NU {
                self.qp.p_diag[base + i] = 2.0 * self.w[k] * self.rdiag[i];
            }
        }
        Ok(())
    }

    /// Knot times from `t0` (first interval shortened to reach the knot grid), interval steps,
    /// quadrature weights, and which feet may carry force at each knot: those in stance on both
    /// sides of it (one side at the ends of the horizon).
    pub(crate) fn set_force_flags(&mut self, t0: f64) {
        let n = self.n;
        let h = self.ps.h();
        let g = self.ps.gait;
        let k_grid = (t0 / h).floor();
        let mut t1 = (k_grid + 1.0) * h;
        if t0 - k_grid * h < 1e-6 * h {
            t1 = k_grid * h + h;
        }
        if t1 - t0 < 1e-6 * h {
            t1 += h;
        }
        self.t[0] = t0;
        for k in 1..n {
            self.t[k] = t1 + (k - 1) as f64 * h;
        }
        for k in 0..n - 1 {
            self.hs[k] = self.t[k + 1] - self.t[k];
        }
        for k in 0..n {
            let a = if k > 0 { self.hs[k - 1] } else { 0.0 };
            let b = if k < n - 1 { self.hs[k] } else { 0.0 };
            self.w[k] = 0.5 * (a + b);
        }
        let stance_int = |leg: usize, k: usize| g.in_stance(leg, 0.5 * (self.t[k] + self.t[k + 1]));
        for leg in 0..N_LEGS {
            for k in 0..n {
                let prev = k > 0 && stance_int(leg, k - 1);
                let next = k + 1 < n && stance_int(leg, k);
                self.force_ok[k][leg] = match (k == 0, k + 1 == n) {
                    (true, true) => false,
                    (true, false) => next,
                    (false, true) => prev,
                    (false, false) => prev && next,
                };
            }
        }
    }

    /// Cleans an input for knot `k`: swing feet and disabled thrust exactly zero.
    pub(crate) fn clean_input(&self, k: usize, u: &mut Input) {
        for leg in 0..N_LEGS {
            if !self.force_ok[k][leg] {
                layout::set_grf(u, leg, &Vector3::zeros());
            }
        }
        if !self.thrust_enabled() {
            layout::set_thrust(u, &Vector3::zeros());
        }
    }

    /// A guess for knot `k` from the reference: body on the reference, legs by IK to the foot
    /// targets, static GRF split inside the cone and thrust for the rest.
    pub fn reference_guess(&self, k: usize) -> (State, Input) {
        let p = &self.model.params;
        let mut x = self.xref[k];
        for leg in 0..N_LEGS {
            let rel = self.target[k][leg] - layout::position(&x);
            if let Ok(q) = leg_ik(p, leg, &rel) {
                layout::set_leg_q(&mut x, leg, &q);
            }
        }
        let mut u = Input::zeros();
        let f_need = -self.model.gravity_s() * p.mass;
        let nst = self.force_ok[k].iter().filter(|&&b| b).count();
        if nst > 0 {
            let mu = 0.8 * self.ps.mu;
            let fz = f_need.z.max(0.0);
            let t = Vector3::new(f_need.x, f_need.y, 0.0);
            let tn = t.norm();
            let scale = if tn > mu * fz { mu * fz / tn } else { 1.0 };
            let fc = Vector3::new(t.x * scale, t.y * scale, fz);
            for leg in 0..N_LEGS {
                if self.force_ok[k][leg] {
                    layout::set_grf(&mut u, leg, &(fc / nst as f64));
                }
            }
            if self.thrust_enabled() {
                let mut th = f_need - fc;
                let tn = th.norm();
                if tn > 0.9 * self.ps.thrust_max {
                    th *= 0.9 * self.ps.thrust_max / tn;
                }
                layout::set_thrust(&mut u, &th);
            }
        }
        (x, u)
    }

    /// Cold start: every knot from [`Self::reference_guess`], knot 0 = x0.
    pub fn cold_start(&mut self) {
        for k in 0..self.n {
            let (x, u) = self.reference_guess(k);
            self.x[k] = x;
            self.u[k] = u;
        }
        self.x[0] = self.x0;
        for k in 0..self.n {
            let mut u = self.u[k];
            self.clean_input(k, &mut u);
            self.u[k] = u;
        }
    }

    /// Sets the iterate from externally provided knots (warm start); knot 0 forced to x0 and
    /// inputs cleaned for the schedule.
    pub fn set_iterate(&mut self, k: usize, x: &State, u: &Input) {
        self.x[k] = *x;
        let mut u = *u;
        self.clean_input(k, &mut u);
        self.u[k] = u;
        if k == 0 {
            self.x[0] = self.x0;
        }
    }

    /// Max stance-knot friction-cone use `‖(u_gx,u_gy)‖ / (μ u_gz)` over knots with u_gz > 1e-3 N.
    pub fn max_cone_use(&self) -> f64 {
        let mut c: f64 = 0.0;
        for k in 0..self.n {
            for leg in 0..N_LEGS {
                if self.force_ok[k][leg] {
                    let f = layout::grf(&self.u[k], leg);
                    if f.z > 1e-3 {
                        c = c.max(f.xy().norm() / (self.ps.mu * f.z));
                    }
                }
            }
        }
        c
    }

    /// Evaluates `f_k` at the iterate (for plan interpolation).
    pub fn knot_derivatives(&mut self, out: &mut [State]) {
        for k in 0..self.n {
            self.model.f(&self.x[k], &self.u[k], &mut out[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::problem::Problem;
    use crate::{GaitSchedule, MpcSettings};
    use hrom::N_LEGS;

    /// Fewest feet allowed to carry force at any interior knot over one gait period of MPC
    /// horizons.
    fn min_support(gait: GaitSchedule) -> usize {
        let mut s = MpcSettings::default();
        s.problem.gait = gait;
        let model = hrom::Model::new(hrom::Params::husky(), 0.3).unwrap();
        let mut p = Problem::new(model, s.problem, s.scp).unwrap();
        let mut least = N_LEGS;
        for i in 0..64 {
            p.set_force_flags(i as f64 * gait.period / 64.0);
            for k in 1..p.n - 1 {
                least = least.min(p.force_ok[k].iter().filter(|&&b| b).count());
            }
        }
        least
    }

    /// The cause of the thrust-less trot's falls, and its cure: with GRF linear between knots,
    /// the duty-0.5 trot has knots where no foot may carry force (the pair switch); the walking
    /// trot always has a pair down.
    #[test]
    fn walking_trot_has_no_unsupported_knot() {
        assert_eq!(min_support(GaitSchedule::trot()), 0);
        assert_eq!(min_support(GaitSchedule::walking_trot()), 2);
        assert_eq!(min_support(GaitSchedule::crawl()), 2);
    }
}
