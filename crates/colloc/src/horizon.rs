//! The data of one horizon that every transcription shares: the model and problem settings, knot
//! times on the gait-aligned grid, interval steps, quadrature weights, which feet may carry
//! force at each knot, foot targets (touchdown points and swing reference), the body reference,
//! the initial state — and the initial guesses built from them (cold start from the reference,
//! warm start from a previous plan).
//!
//! Nothing here knows a QP: a [`crate::transcription::Transcription`] reads the horizon.

use crate::error::{check_finite, CollocError};
use crate::gait::swing_reference;
use crate::iterate::Iterate;
use crate::plan::{Plan, PlanSample};
use crate::settings::ProblemSettings;
use hrom::kinematics::{foot_position, leg_ik_world};
use hrom::layout;
use hrom::{Input, Model, State, N_LEGS};
use nalgebra::{Matrix3, Vector3};

/// Horizon and schedule data (`new` allocates them for `ps.knots` knots; `set` only writes).
pub(crate) struct Horizon {
    /// HROM on the planning slope.
    pub(crate) model: Model,
    /// Problem settings (validated).
    pub(crate) ps: ProblemSettings,
    /// Number of knots N.
    pub(crate) n: usize,
    /// Knot times (s).
    pub(crate) t: Vec<f64>,
    /// Interval steps `h_k = t_k+1 − t_k` (s), N − 1.
    pub(crate) hs: Vec<f64>,
    /// Trapezoidal quadrature weights of the knots (s).
    pub(crate) w: Vec<f64>,
    /// Whether each foot may carry force at each knot (stance on both sides of it).
    pub(crate) force_ok: Vec<[bool; N_LEGS]>,
    /// Foot targets at the knots (S, m): touchdown points in stance, swing reference in swing.
    pub(crate) target: Vec<[Vector3<f64>; N_LEGS]>,
    /// Reference states at the knots.
    pub(crate) xref: Vec<State>,
    /// Initial state (the first knot is fixed to it).
    pub(crate) x0: State,
    /// Ground normal under each foot (planning frame, unit): the axis of its friction cone when
    /// `ps.local_cones` is on. Default z.
    pub(crate) foot_normal: [Vector3<f64>; N_LEGS],
    /// Each foot's own ground where it is not the plane z = 0 (a point on it and its normal,
    /// planning frame): the swing lands on it. Default none.
    pub(crate) foot_ground: [Option<(Vector3<f64>, Vector3<f64>)>; N_LEGS],
}

impl Horizon {
    /// Buffers for `ps.knots` knots (the caller has validated `ps`).
    pub(crate) fn new(model: Model, ps: ProblemSettings) -> Self {
        let n = ps.knots;
        Self {
            model,
            ps,
            n,
            t: vec![0.0; n],
            hs: vec![0.0; n - 1],
            w: vec![0.0; n],
            force_ok: vec![[false; N_LEGS]; n],
            target: vec![[Vector3::zeros(); N_LEGS]; n],
            xref: vec![State::zeros(); n],
            x0: State::zeros(),
            foot_normal: [Vector3::z(); N_LEGS],
            foot_ground: [None; N_LEGS],
        }
    }

    /// The μ of the friction cones at this linearisation: `μ_plan`, or `s μ_plan`
    /// ([`crate::settings::ProblemSettings::transition_mu_scale`]) with local cones while the
    /// feet stand across a convex edge — a front foot's ground normal more than
    /// `transition_angle_deg` from a hind foot's and turned forward of it (a crest, or a slope
    /// that eases): there a front foot steps onto ground that falls away from the chord the
    /// foothold map knows, lands late, and the hind feet carry the body alone at their planned
    /// cones' edge. A concave edge (the slope steepening ahead) keeps `μ_plan`.
    pub(crate) fn cone_mu(&self) -> f64 {
        let ps = &self.ps;
        if !ps.local_cones || ps.transition_mu_scale >= 1.0 {
            return ps.mu;
        }
        let cos_max = ps.transition_angle_deg.to_radians().cos();
        let n = &self.foot_normal;
        // legs FR, FL ahead of HR, HL; the walking direction is Ŝ's +x
        let convex = (0..2).any(|f| (2..N_LEGS).any(|h| n[f].dot(&n[h]) < cos_max && n[f].x > n[h].x));
        if convex {
            ps.transition_mu_scale * ps.mu
        } else {
            ps.mu
        }
    }

    /// The cone axes of foot `leg`: rows `[n; t₁; t₂]` with `t₁ = ŷ × n` normalised (the x axis
    /// for `n = z`) and `t₂ = n × t₁`.
    pub(crate) fn cone_axes(&self, leg: usize) -> nalgebra::Matrix3<f64> {
        let n = self.foot_normal[leg];
        let t1 = Vector3::y().cross(&n);
        let t1 = if t1.norm() > 1e-9 { t1.normalize() } else { Vector3::x() };
        let t2 = n.cross(&t1);
        nalgebra::Matrix3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
    }

    /// Moves the horizon onto a slope of `slope_rad` (rad, [0, π]): gravity `g_S(θ)` of the
    /// dynamics and the slope-dependent references (lean shift, from the next `set`). The same
    /// angle twice is a no-op; an angle outside [0, π] is an error and keeps the old slope.
    pub(crate) fn set_slope(&mut self, slope_rad: f64) -> Result<(), CollocError> {
        if slope_rad.to_bits() != self.model.slope().to_bits() {
            self.model = Model::new(self.model.params, slope_rad)?;
        }
        Ok(())
    }

    /// Moves the horizon into a planning frame whose gravity is `g_s` (m/s², the full vector:
    /// [`Model::with_gravity`]); the same vector twice is a no-op; an error keeps the old model.
    pub(crate) fn set_gravity(&mut self, g_s: &Vector3<f64>) -> Result<(), CollocError> {
        if g_s.map(f64::to_bits) != self.model.gravity_s().map(f64::to_bits) {
            self.model = Model::with_gravity(self.model.params, *g_s)?;
        }
        Ok(())
    }

    /// Sets knot times from `t0` (first interval shortened to reach the knot grid), the schedule
    /// data (force flags, foot targets) and the reference, for initial state `x0`.
    pub(crate) fn set(&mut self, t0: f64, x0: &State) -> Result<(), CollocError> {
        check_finite("x0", x0.as_slice())?;
        check_finite("t0", &[t0])?;
        let n = self.n;
        let g = self.ps.gait;
        self.x0 = *x0;
        self.set_times(t0);
        let stance_int = |leg: usize, k: usize, t: &[f64]| g.in_stance(leg, 0.5 * (t[k] + t[k + 1]));
        let p = self.model.params;
        let p0 = layout::position(x0);
        let rf = self.ps.reference;
        let v = rf.speed;
        let shift = rf.lean_shift(self.model.slope(), &p);
        let grounds = self.foot_ground;
        let landing = |leg: usize, t_td: f64| -> Vector3<f64> {
            let tc = t_td + 0.5 * g.stance_duration(leg) - t0;
            let lh = p.hip_offset[leg];
            let (x, y) = (p0.x + v * tc + lh.x + shift, p0.y + lh.y);
            // on the foot's own ground where it has one (a foot on another facet), else z = 0
            Vector3::new(x, y, ground_height(grounds[leg], x, y))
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
        let follow = rf.follow_ground && grounds.iter().any(Option::is_some);
        for k in 0..n {
            let mut xr = State::zeros();
            let q = Vector3::from(rf.leaned_posture(self.model.slope(), &p));
            for leg in 0..N_LEGS {
                layout::set_leg_q(&mut xr, leg, &q);
            }
            let x = p0.x + v * (self.t[k] - t0);
            let (z, vz, rot, pitch_rate) = if follow {
                let g = self.ground_pose(x, p0.y);
                let rot = *nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), -g.alpha).matrix();
                (g.z, v * g.dz_dx, rot, v * g.dalpha_dx)
            } else {
                (rf.height, 0.0, Matrix3::identity(), 0.0)
            };
            layout::set_rotation(&mut xr, &rot);
            layout::set_position(&mut xr, &Vector3::new(x, p0.y, z));
            layout::set_velocity(&mut xr, &Vector3::new(v, 0.0, vz));
            // R_y(−α): ω_b = −α̇ ŷ
            layout::set_omega(&mut xr, &Vector3::new(0.0, -pitch_rate, 0.0));
            self.xref[k] = xr;
        }
        Ok(())
    }

    /// The body reference over the feet's own grounds ([`crate::settings::Reference::follow_ground`])
    /// with the COM at `(x, y)`: the line from the hind hips' ground to the front hips' (each
    /// pair's mean, a foot's own ground or the plane z = 0 under its hip, [`ground_height_rate`])
    /// gives the pitch `α = atan s` and the COM's ground height `z_g` (the line at the COM); the
    /// COM `h / cos α` above it, so `h` from the line. A foot's own ground is the whole plane
    /// through its foothold, also under a hip that has not reached that facet yet: a front foot
    /// on a ramp ahead of its hip lowers the front of the reference (nose down, the ramp's
    /// extension under the hip) until the hips get there — measured better than keeping such a
    /// hip on the plane z = 0 until it crosses the edge (told the terrain, thrust-less recipe,
    /// seed 0: flat → 30° 4.6 against 23.9 mm, flat → 20° 3.0 against 24.7 mm). With the hips' ground
    /// heights linear in x the rates along x are exact: `s' = (z_f' − z_h') / (x_f − x_h)`,
    /// `α' = s' / (1 + s²)`, `z' = z_g' + h tan α sec α · α'` (before they were, `v tan α` and no
    /// pitch rate: 6.4 and 8.1 mm).
    fn ground_pose(&self, x: f64, y: f64) -> GroundPose {
        let p = &self.model.params;
        let pair = |legs: [usize; 2]| {
            let hx = 0.5 * (p.hip_offset[legs[0]].x + p.hip_offset[legs[1]].x);
            let g =
                legs.map(|leg| ground_height_rate(self.foot_ground[leg], x + hx, y + p.hip_offset[leg].y));
            (hx, 0.5 * (g[0].0 + g[1].0), 0.5 * (g[0].1 + g[1].1))
        };
        let ((xf, zf, dzf), (xh, zh, dzh)) = (pair([0, 1]), pair([2, 3]));
        let (slope, dslope) = ((zf - zh) / (xf - xh), (dzf - dzh) / (xf - xh));
        let (alpha, dalpha_dx) = (slope.atan(), dslope / (1.0 + slope * slope));
        let (z_g, dz_g) = (zh - slope * xh, dzh - dslope * xh);
        let h = self.ps.reference.height;
        GroundPose {
            z: z_g + h / alpha.cos(),
            dz_dx: dz_g + h * alpha.tan() / alpha.cos() * dalpha_dx,
            alpha,
            dalpha_dx,
        }
    }

    /// Knot times from `t0` (first interval shortened to reach the knot grid), interval steps,
    /// quadrature weights, and which feet may carry force at each knot: those in stance on both
    /// sides of it (one side at the ends of the horizon). The contact pattern — what a QP
    /// structure depends on — is a function of these alone.
    pub(crate) fn set_times(&mut self, t0: f64) {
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

    /// Whether thrust is a decision (`T_max > 0`).
    pub(crate) fn thrust_enabled(&self) -> bool {
        self.ps.thrust_max > 0.0
    }

    /// Whether leg `leg` is in stance on interval `k` (at its midpoint time).
    pub(crate) fn stance_on_interval(&self, leg: usize, k: usize) -> bool {
        self.ps.gait.in_stance(leg, 0.5 * (self.t[k] + self.t[k + 1]))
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

    /// Puts the legs of `x` on the foot targets of knot `k` by inverse kinematics for the body
    /// pose of `x`; a leg whose target is out of its reach or joint box keeps its coordinates.
    pub(crate) fn legs_to_targets(&self, k: usize, x: &mut State) {
        let p = &self.model.params;
        for leg in 0..N_LEGS {
            if let Ok(q) = leg_ik_world(p, x, leg, &self.target[k][leg]) {
                layout::set_leg_q(x, leg, &q);
            }
        }
    }

    /// A guess for knot `k` from the reference: body on the reference, legs by IK to the foot
    /// targets, static GRF split inside the cone and thrust for the rest.
    pub(crate) fn reference_guess(&self, k: usize) -> (State, Input) {
        let p = &self.model.params;
        let mut x = self.xref[k];
        self.legs_to_targets(k, &mut x);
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

    /// Sets knot `k` of the iterate to `(x, u)`, knot 0 forced to `x0` and the input cleaned for
    /// the schedule.
    fn set_knot(&self, it: &mut Iterate, k: usize, x: &State, u: &Input) {
        it.x[k] = if k == 0 { self.x0 } else { *x };
        let mut u = *u;
        self.clean_input(k, &mut u);
        it.u[k] = u;
    }

    /// Cold start: every knot from [`Self::reference_guess`], knot 0 = x0.
    pub(crate) fn cold_start(&self, it: &mut Iterate) {
        for k in 0..self.n {
            let (x, u) = self.reference_guess(k);
            self.set_knot(it, k, &x, &u);
        }
    }

    /// Warm start from `prev` (the previous plan) shifted in time: knots inside its horizon are
    /// sampled from it; beyond it the gait is periodic, so they take the previous plan one period
    /// earlier (same contact phase), the body moved up the slope by the reference speed times
    /// the period and the legs by IK to the targets. Knot 0 = x0, inputs cleaned. No allocation.
    pub(crate) fn warm_start_from(&self, prev: &Plan, it: &mut Iterate) {
        let mut s = PlanSample::default();
        let end = prev.end_time();
        let period = self.ps.gait.period;
        for k in 0..self.n {
            let tk = self.t[k];
            if tk <= end {
                prev.sample(tk, &mut s);
                self.set_knot(it, k, &s.x, &s.u);
            } else {
                let back = ((tk - end) / period).ceil() * period;
                prev.sample(tk - back, &mut s);
                let mut x = s.x;
                let pos = layout::position(&x) + Vector3::new(self.ps.reference.speed * back, 0.0, 0.0);
                layout::set_position(&mut x, &pos);
                self.legs_to_targets(k, &mut x);
                self.set_knot(it, k, &x, &s.u);
            }
        }
    }

    /// Max stance-knot friction-cone use `‖(u_gx,u_gy)‖ / (μ u_gz)` of the iterate over knots
    /// with u_gz > 1e-3 N.
    pub(crate) fn max_cone_use(&self, it: &Iterate) -> f64 {
        let mu = self.cone_mu();
        let mut c: f64 = 0.0;
        for k in 0..self.n {
            for leg in 0..N_LEGS {
                if self.force_ok[k][leg] {
                    let f = layout::grf(&it.u[k], leg);
                    if f.z > 1e-3 {
                        c = c.max(f.xy().norm() / (mu * f.z));
                    }
                }
            }
        }
        c
    }
}

/// The COM reference over the feet's grounds at one COM position ([`Horizon::ground_pose`]).
struct GroundPose {
    /// COM height (m, planning frame).
    z: f64,
    /// Its rate per metre along x (–).
    dz_dx: f64,
    /// Pitch `α` of the hips' ground line, nose up where the ground rises ahead (rad).
    alpha: f64,
    /// Its rate per metre along x (rad/m).
    dalpha_dx: f64,
}

/// Height of a foot's own ground (a point on it and its normal, planning frame) at `(x, y)` (m)
/// and its rate along x (–); the plane z = 0 without one, or for ground steeper than ≈ 84°
/// against the planning frame.
fn ground_height_rate(ground: Option<(Vector3<f64>, Vector3<f64>)>, x: f64, y: f64) -> (f64, f64) {
    match ground {
        Some((q, n)) if n.z > 0.1 => (q.z - (n.x * (x - q.x) + n.y * (y - q.y)) / n.z, -n.x / n.z),
        _ => (0.0, 0.0),
    }
}

/// Height of a foot's own ground at `(x, y)` (m, [`ground_height_rate`]).
fn ground_height(ground: Option<(Vector3<f64>, Vector3<f64>)>, x: f64, y: f64) -> f64 {
    ground_height_rate(ground, x, y).0
}

#[cfg(test)]
mod tests {
    use super::Horizon;
    use crate::{GaitSchedule, MpcSettings};
    use hrom::N_LEGS;

    /// Fewest feet allowed to carry force at any interior knot over one gait period of MPC
    /// horizons.
    fn min_support(gait: GaitSchedule) -> usize {
        let mut s = MpcSettings::default();
        s.problem.gait = gait;
        let model = hrom::Model::new(hrom::Params::husky(), 0.3).unwrap();
        let mut hz = Horizon::new(model, s.problem);
        let mut least = N_LEGS;
        for i in 0..64 {
            hz.set_times(i as f64 * gait.period / 64.0);
            for k in 1..hz.n - 1 {
                least = least.min(hz.force_ok[k].iter().filter(|&&b| b).count());
            }
        }
        least
    }

    /// `follow_ground`: the body reference rises and pitches with the ground under the front
    /// hips (exactly the line from the hind hips' ground to the front hips', the front feet's
    /// ramp extended back under hips not yet over it), its vertical velocity and pitch rate are
    /// those of that pose along the reference's motion (against central differences), and
    /// without a foot's own ground it is the plain reference, bit for bit.
    #[test]
    fn the_reference_follows_the_feet_grounds() {
        use hrom::{layout, State};
        use nalgebra::Vector3;
        let mut s = MpcSettings::default();
        s.problem.reference.follow_ground = true;
        let h = s.problem.reference.height;
        let model = hrom::Model::new(hrom::Params::husky(), 0.0).unwrap();
        let p = model.params;
        let mut x0 = State::zeros();
        layout::set_position(&mut x0, &Vector3::new(0.0, 0.0, h));
        for leg in 0..N_LEGS {
            layout::set_leg_q(&mut x0, leg, &Vector3::new(0.0, 0.0, 0.3));
        }
        let mut plain = Horizon::new(model, s.problem);
        plain.ps.reference.follow_ground = false;
        let mut hz = Horizon::new(model, s.problem);
        // no foot on another ground: the plain reference
        plain.set(0.0, &x0).unwrap();
        hz.set(0.0, &x0).unwrap();
        assert_eq!(hz.xref, plain.xref);
        // front feet on a 30° ramp rising from x = 0.2 m, ahead of the front hips at the start
        let (a, x_ramp) = (30f64.to_radians(), 0.2);
        let ramp =
            Some((Vector3::new(x_ramp + 0.1, 0.0, 0.1 * a.tan()), Vector3::new(-a.sin(), 0.0, a.cos())));
        for h in [&mut hz, &mut plain] {
            h.foot_ground = [ramp, ramp, None, None];
            h.set(0.0, &x0).unwrap();
        }
        let xf = 0.5 * (p.hip_offset[0].x + p.hip_offset[1].x);
        let xh = 0.5 * (p.hip_offset[2].x + p.hip_offset[3].x);
        for k in 0..hz.n {
            let (r, c) = (&hz.xref[k], layout::position(&hz.xref[k]));
            let zf = (c.x + xf - x_ramp) * a.tan();
            let slope = zf / (xf - xh);
            let alpha = slope.atan();
            assert!((c.z - (-slope * xh + h / alpha.cos())).abs() < 1e-12, "knot {k}: {c}");
            // pitched by α (nose up where the line rises ahead)
            let x_axis = layout::rotation(r).column(0).into_owned();
            assert!((x_axis - Vector3::new(alpha.cos(), 0.0, alpha.sin())).norm() < 1e-12);
            // rates: the pose's central differences along x times the speed
            let (v, w) = (layout::velocity(r), layout::omega(r));
            let d = 1e-5;
            let (ahead, behind) = (hz.ground_pose(c.x + d, c.y), hz.ground_pose(c.x - d, c.y));
            let dz = (ahead.z - behind.z) / (2.0 * d);
            let da = (ahead.alpha - behind.alpha) / (2.0 * d);
            assert!(v.x > 0.0 && dz > 0.1 && da > 0.1, "knot {k}: dz/dx {dz}, dα/dx {da}");
            assert!((v.z - v.x * dz).abs() < 1e-8, "knot {k}: {} against {}", v.z, v.x * dz);
            assert!((w - Vector3::new(0.0, -v.x * da, 0.0)).norm() < 1e-8, "knot {k}: ω {w}");
            // follow off: level, h above the plane
            let cp = layout::position(&plain.xref[k]);
            assert_eq!((cp.x, cp.z), (c.x, h));
            assert_eq!(layout::rotation(&plain.xref[k]), nalgebra::Matrix3::identity());
        }
        // at the start the ramp's extension back under the front hips lowers the reference
        // (nose down); the hips reach the ramp within the horizon: it rises and pitches up
        let (first, last) = (layout::position(&hz.xref[0]), layout::position(&hz.xref[hz.n - 1]));
        assert!(first.z < h - 0.005 && last.z > h + 0.005, "{first} … {last}");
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
