//! HROM dynamics `ẋ = f_ROM(x, u)` (paper Eq. 2–6) and its analytic Jacobians.
//!
//! Written out (DESIGN §4):
//! ```text
//! q̇_L' = q̇_L,   q̈_L = u_L
//! Ṙ = R [ω]×                      (columns: ċ_1 = ω3 c_2 − ω2 c_3, …)
//! ṗ_b = ṗ_b
//! J ω̇ = −ω × Jω + Σ_i l_i × (Rᵀ u_g,i)
//! m p̈_b = m g_S + Σ_i u_g,i + u_T
//! ```
//! `R` is read from `x` as stored; `f` does not project it onto SO(3).
#![allow(non_snake_case)]
use crate::error::{check_all_finite, check_range, HromError};
use crate::kinematics::{leg_vector, LegTrig};
use crate::layout::{self, OMEGA, P_B, QD_L, Q_L, R, U_G, U_L, U_T, V_B};
use crate::params::Params;
use crate::so3::skew;
use crate::{Dfdu, Dfdx, Input, State};
use nalgebra::{Matrix3, Vector3};

/// Gravity in the slope frame, `g_S(θ) = g (−sin θ, 0, −cos θ)` (m/s²), `slope_rad` = θ.
pub fn gravity_in_slope_frame(g: f64, slope_rad: f64) -> Vector3<f64> {
    Vector3::new(-g * libm::sin(slope_rad), 0.0, -g * libm::cos(slope_rad))
}

/// HROM on a slope: parameters plus the slope angle, validated once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Physical parameters.
    pub params: Params,
    slope: f64,
    g_s: Vector3<f64>,
    j_inv: Vector3<f64>,
}

impl Model {
    /// A validated model on a slope of `slope_rad` (rad, allowed [−π, π]: 0 flat, π/2 a wall,
    /// beyond an overhang; negative: walking down a slope).
    pub fn new(params: Params, slope_rad: f64) -> Result<Self, HromError> {
        params.validate()?;
        check_range("slope", slope_rad, -core::f64::consts::PI, core::f64::consts::PI)?;
        Ok(Self {
            params,
            slope: slope_rad,
            g_s: gravity_in_slope_frame(params.gravity, slope_rad),
            j_inv: params.inertia.map(|v| 1.0 / v),
        })
    }

    /// A validated model in a planning frame S whose gravity is `g_s` (m/s², S frame) — the
    /// full vector, so also a planning plane tilted sideways against gravity (a lateral part
    /// `g_y`), which [`Model::new`]'s `g_S(θ)` lacks. The slope angle is θ = atan2(−g_x, −g_z)
    /// (the tilt along x, for the slope-dependent references). Errors: a non-finite entry, or a
    /// magnitude outside [0.5, 1.5] of `params.gravity` (not a gravity estimate).
    pub fn with_gravity(params: Params, g_s: Vector3<f64>) -> Result<Self, HromError> {
        check_all_finite("gravity", g_s.as_slice())?;
        let g = params.gravity;
        check_range("gravity magnitude", g_s.norm(), 0.5 * g, 1.5 * g)?;
        let mut m = Self::new(params, libm::atan2(-g_s.x, -g_s.z))?;
        m.g_s = g_s;
        Ok(m)
    }

    /// Slope angle θ (rad).
    pub fn slope(&self) -> f64 {
        self.slope
    }

    /// Gravity in S (m/s²).
    pub fn gravity_s(&self) -> Vector3<f64> {
        self.g_s
    }

    /// Checks that a state and an input are finite (NaN never enters a model call silently when
    /// data comes from outside).
    pub fn check(&self, x: &State, u: &Input) -> Result<(), HromError> {
        check_all_finite("x", x.as_slice())?;
        check_all_finite("u", u.as_slice())
    }

    /// `ẋ = f_ROM(x, u)` (paper Eq. 6), written into `xdot`.
    pub fn f(&self, x: &State, u: &Input, xdot: &mut State) {
        let p = &self.params;
        // Legs: q̇ and q̈ = u_L.
        xdot.fixed_rows_mut::<12>(Q_L).copy_from(&x.fixed_rows::<12>(QD_L));
        xdot.fixed_rows_mut::<12>(QD_L).copy_from(&u.fixed_rows::<12>(U_L));
        let rot = layout::rotation(x);
        let w = layout::omega(x);
        // Ṙ = R [ω]×.
        let rdot = rot * skew(&w);
        xdot.as_mut_slice()[R..R + 9].copy_from_slice(rdot.as_slice());
        // ṗ_b.
        xdot.fixed_rows_mut::<3>(P_B).copy_from(&x.fixed_rows::<3>(V_B));
        // Rotational and translational dynamics.
        let J = p.inertia;
        let mut tau = -w.cross(&J.component_mul(&w));
        let mut force = self.g_s * p.mass + layout::thrust(u);
        for leg in 0..4 {
            let f = layout::grf(u, leg);
            let l = p.hip_offset[leg] + LegTrig::new(&layout::leg_q(x, leg)).foot();
            tau += l.cross(&(rot.transpose() * f));
            force += f;
        }
        xdot.fixed_rows_mut::<3>(OMEGA).copy_from(&tau.component_mul(&self.j_inv));
        xdot.fixed_rows_mut::<3>(V_B).copy_from(&(force / p.mass));
    }

    /// Analytic `∂f/∂x` (NX×NX) and `∂f/∂u` (NX×NU) at `(x, u)`. Both are overwritten.
    pub fn jacobians(&self, x: &State, u: &Input, dfdx: &mut Dfdx, dfdu: &mut Dfdu) {
        let trig = self.leg_trig(x);
        self.dfdx_with(x, u, &trig, dfdx);
        self.dfdu_with(x, &trig, dfdu);
    }

    fn leg_trig(&self, x: &State) -> [LegTrig; 4] {
        core::array::from_fn(|leg| LegTrig::new(&layout::leg_q(x, leg)))
    }

    /// Analytic `∂f/∂x`, NX×NX.
    pub fn dfdx(&self, x: &State, u: &Input, A: &mut Dfdx) {
        self.dfdx_with(x, u, &self.leg_trig(x), A)
    }

    fn dfdx_with(&self, x: &State, u: &Input, trig: &[LegTrig; 4], A: &mut Dfdx) {
        let p = &self.params;
        A.as_mut_slice().fill(0.0);
        for i in 0..12 {
            A[(Q_L + i, QD_L + i)] = 1.0;
        }
        for i in 0..3 {
            A[(P_B + i, V_B + i)] = 1.0;
        }
        let rot = layout::rotation(x);
        let w = layout::omega(x);
        let c = [rot.column(0).into_owned(), rot.column(1).into_owned(), rot.column(2).into_owned()];
        // Ṙ columns: ċ_1 = ω3 c_2 − ω2 c_3; ċ_2 = −ω3 c_1 + ω1 c_3; ċ_3 = ω2 c_1 − ω1 c_2.
        let I3 = Matrix3::<f64>::identity();
        let set_block = |A: &mut Dfdx, r: usize, col: usize, m: &Matrix3<f64>| {
            A.fixed_view_mut::<3, 3>(r, col).copy_from(m);
        };
        set_block(A, R, R + 3, &(I3 * w.z));
        set_block(A, R, R + 6, &(I3 * -w.y));
        set_block(A, R + 3, R, &(I3 * -w.z));
        set_block(A, R + 3, R + 6, &(I3 * w.x));
        set_block(A, R + 6, R, &(I3 * w.y));
        set_block(A, R + 6, R + 3, &(I3 * -w.x));
        // ∂ċ_j/∂ω: ċ_1 = [0, −c_3, c_2] ω; ċ_2 = [c_3, 0, −c_1] ω; ċ_3 = [−c_2, c_1, 0] ω.
        let z = Vector3::zeros();
        let dc_dw = [[z, -c[2], c[1]], [c[2], z, -c[0]], [-c[1], c[0], z]];
        for (j, cols) in dc_dw.iter().enumerate() {
            for (k, col) in cols.iter().enumerate() {
                A.fixed_view_mut::<3, 1>(R + 3 * j, OMEGA + k).copy_from(col);
            }
        }
        // ω̇ = J⁻¹(−ω × Jω + Σ l_i × (Rᵀ f_i)).
        let J = p.inertia;
        let jinv = Matrix3::from_diagonal(&self.j_inv);
        let Jm = Matrix3::from_diagonal(&J);
        let dtau_dw = -skew(&w) * Jm + skew(&J.component_mul(&w));
        set_block(A, OMEGA, OMEGA, &(jinv * dtau_dw));
        let mut dtau_dR = [Matrix3::zeros(); 3];
        for (leg, tr) in trig.iter().enumerate() {
            let f = layout::grf(u, leg);
            let l = p.hip_offset[leg] + tr.foot();
            let fb = rot.transpose() * f;
            // ∂(l × a)/∂l = −[a]×, l depends on q_i through D_i.
            let dq = jinv * (-skew(&fb) * tr.jacobian());
            set_block(A, OMEGA, Q_L + 3 * leg, &dq);
            // a = Rᵀ f: ∂a/∂c_j = e_j fᵀ, so ∂(l × a)/∂c_j = [l]× e_j fᵀ.
            let sl = skew(&l);
            for (j, acc) in dtau_dR.iter_mut().enumerate() {
                *acc += sl.column(j) * f.transpose();
            }
        }
        for (j, m) in dtau_dR.iter().enumerate() {
            set_block(A, OMEGA, R + 3 * j, &(jinv * m));
        }
    }

    /// Analytic `∂f/∂u`, NX×NU (depends on `x` only: `f` is affine in `u`).
    pub fn dfdu(&self, x: &State, B: &mut Dfdu) {
        self.dfdu_with(x, &self.leg_trig(x), B)
    }

    fn dfdu_with(&self, x: &State, trig: &[LegTrig; 4], B: &mut Dfdu) {
        let p = &self.params;
        B.as_mut_slice().fill(0.0);
        for i in 0..12 {
            B[(QD_L + i, U_L + i)] = 1.0;
        }
        let rot = layout::rotation(x);
        let jinv = Matrix3::from_diagonal(&self.j_inv);
        let minv = 1.0 / p.mass;
        for (leg, tr) in trig.iter().enumerate() {
            let l = p.hip_offset[leg] + tr.foot();
            B.fixed_view_mut::<3, 3>(OMEGA, U_G + 3 * leg).copy_from(&(jinv * skew(&l) * rot.transpose()));
            B.fixed_view_mut::<3, 3>(V_B, U_G + 3 * leg).copy_from(&(Matrix3::identity() * minv));
        }
        B.fixed_view_mut::<3, 3>(V_B, U_T).copy_from(&(Matrix3::identity() * minv));
    }

    /// Total kinetic energy `½ m ‖ṗ_b‖² + ½ ωᵀ J ω` (J).
    pub fn kinetic_energy(&self, x: &State) -> f64 {
        let w = layout::omega(x);
        let v = layout::velocity(x);
        0.5 * self.params.mass * v.norm_squared() + 0.5 * w.dot(&self.params.inertia.component_mul(&w))
    }

    /// Angular momentum about the COM in S, `R J ω` (kg·m²/s).
    pub fn angular_momentum_s(&self, x: &State) -> Vector3<f64> {
        let w = layout::omega(x);
        layout::rotation(x) * self.params.inertia.component_mul(&w)
    }

    /// The least-norm GRF that holds the body still against gravity and thrust `u_T` with the
    /// given feet in stance (`stance[i]`): minimises `Σ ‖u_g,i‖²` subject to zero net force and
    /// zero net moment about the COM. Returns `None` if fewer than three non-collinear stance feet
    /// make the 6×3n system rank-deficient.
    pub fn static_grf(
        &self,
        x: &State,
        thrust: &Vector3<f64>,
        stance: [bool; 4],
    ) -> Option<[Vector3<f64>; 4]> {
        let p = &self.params;
        let rot = layout::rotation(x);
        // A f = b with A = [I …; [R l_i]× …] (6×12), b = (−(m g + u_T), 0).
        let mut a = nalgebra::SMatrix::<f64, 6, 12>::zeros();
        for (leg, _) in stance.iter().enumerate().filter(|(_, s)| **s) {
            let l_s = rot * leg_vector(p, leg, &layout::leg_q(x, leg));
            a.fixed_view_mut::<3, 3>(0, 3 * leg).copy_from(&Matrix3::identity());
            a.fixed_view_mut::<3, 3>(3, 3 * leg).copy_from(&skew(&l_s));
        }
        let mut b = nalgebra::SVector::<f64, 6>::zeros();
        b.fixed_rows_mut::<3>(0).copy_from(&-(self.g_s * p.mass + thrust));
        let aat = a * a.transpose();
        let y = aat.cholesky()?.solve(&b);
        let f = a.transpose() * y;
        Some(core::array::from_fn(|leg| Vector3::new(f[3 * leg], f[3 * leg + 1], f[3 * leg + 2])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::standing_state;

    #[test]
    fn quasi_static_standing_has_no_body_acceleration() {
        let p = Params::husky();
        let m = Model::new(p, 0.0).unwrap();
        let x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
        let f = m.static_grf(&x, &Vector3::zeros(), [true; 4]).unwrap();
        let mut u = Input::zeros();
        for (leg, fi) in f.iter().enumerate() {
            layout::set_grf(&mut u, leg, fi);
        }
        let mut xd = State::zeros();
        m.f(&x, &u, &mut xd);
        assert!(layout::velocity(&xd).norm() < 1e-12, "{}", layout::velocity(&xd));
        assert!(xd.fixed_rows::<3>(OMEGA).norm() < 1e-12);
        let fz: f64 = f.iter().map(|v| v.z).sum();
        assert!((fz - p.mass * 9.81).abs() < 1e-9);
    }

    #[test]
    fn a_lateral_gravity_accelerates_the_com_sideways() {
        let p = Params::husky();
        let x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
        let u = Input::zeros();
        let th = 0.4_f64;
        // the slope's own gravity: the model of `new`, bit for bit
        let f = |m: &Model| {
            let mut xdot = State::zeros();
            m.f(&x, &u, &mut xdot);
            xdot
        };
        let a = Model::new(p, th).unwrap();
        let b = Model::with_gravity(p, gravity_in_slope_frame(p.gravity, th)).unwrap();
        assert_eq!(f(&a), f(&b));
        assert!((a.slope() - b.slope()).abs() < 1e-15);
        // tilted 5° sideways: the COM falls sideways at g_y, the slope angle along x unchanged
        let roll = 5f64.to_radians();
        let g = Vector3::new(-th.sin() * roll.cos(), roll.sin(), -th.cos() * roll.cos()) * p.gravity;
        let c = Model::with_gravity(p, g).unwrap();
        let dv = layout::velocity(&f(&c)) - layout::velocity(&f(&a));
        assert!((dv - (g - a.gravity_s())).norm() < 1e-12, "{dv}");
        assert!((c.slope() - th).abs() < 1e-12);
        for bad in [Vector3::new(f64::NAN, 0.0, -9.81), Vector3::new(0.0, 0.0, -1.0)] {
            assert!(Model::with_gravity(p, bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn bad_slope_and_params_are_errors() {
        assert!(Model::new(Params::husky(), f64::NAN).is_err());
        assert!(Model::new(Params::husky(), -3.2).is_err());
        assert!(Model::new(Params::husky(), -0.1).is_ok());
        assert!(Model::new(Params::husky(), 4.0).is_err());
    }
}
