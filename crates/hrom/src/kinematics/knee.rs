//! The plant's knee leg (thigh + shin) and its maps to HROM's leg coordinates — the one place
//! where the knee-leg geometry (reach, law of cosines, joint Jacobians) lives.
//!
//! Plant leg joints `q_p = (α, θ_s, θ_k)`: frontal hip angle α about body x (proximal), sagittal
//! hip angle θ_s about the hip link's y axis, knee angle θ_k about the thigh's y axis (θ_k < 0: the
//! knee points backwards). Foot (ball centre) relative to the hip, body frame:
//!
//! `d = R_x(α) [R_y(θ_s) (0, 0, −l₁) + R_y(θ_s + θ_k) (0, 0, −l₂)]`.
//!
//! The sagittal part equals `R_y(θ_s + β) (0, 0, −r)` with `r² = l₁² + l₂² + 2 l₁ l₂ cos θ_k` and
//! `β = atan2(l₂ sin θ_k, l₁ + l₂ cos θ_k)`, so HROM's `d = R_x(γ) R_y(φ) (0, 0, −r)`
//! ([`super::foot_from_hip`]) is met by `γ = α`, `φ = θ_s + β`, `r = r(θ_k)`. Plant → HROM goes
//! through the foot position and [`super::leg_ik_from_hip`]; rates through the Jacobians,
//! `J_p(q_p) q̇_p = ḋ = D(q_H) q̇_H`.
//!
//! Trigonometry is the `libm` crate's (this crate is `no_std`), the same on the host and on the
//! flight controller.
#![allow(non_snake_case)]

use super::{foot_from_hip_jacobian, leg_ik_from_hip, leg_rates_from_hip_velocity};
use crate::error::HromError;
use crate::layout;
use crate::params::{JointLimits, Params};
use crate::{State, N_LEGS};
use nalgebra::{Matrix3, Vector3};

/// Link lengths of a knee leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KneeLeg {
    /// Thigh length l₁, hip to knee (m). Default 0.20.
    pub thigh: f64,
    /// Shin length l₂, knee to foot centre (m). Default 0.20.
    pub shin: f64,
}

/// Joint boxes wide enough that [`leg_ik_from_hip`] never refuses a posture the plant can take.
fn permissive_limits() -> JointLimits {
    JointLimits {
        phi: [-core::f64::consts::FRAC_PI_2, core::f64::consts::FRAC_PI_2],
        gamma: [-core::f64::consts::PI, core::f64::consts::PI],
        r: [1e-6, 1e3],
        ..JointLimits::default()
    }
}

#[inline]
fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = libm::sincos(a);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

impl KneeLeg {
    /// The leg of the given parameters (`thigh_length`, `shin_length`).
    pub fn from_params(p: &Params) -> Self {
        Self { thigh: p.thigh_length, shin: p.shin_length }
    }

    /// Shortest and longest hip-to-foot distance the knee reaches (m): `|l₁ − l₂|`, `l₁ + l₂`.
    pub fn reach(&self) -> [f64; 2] {
        [(self.thigh - self.shin).abs(), self.thigh + self.shin]
    }

    /// Knee angle θ_k (rad, ≤ 0: bent backwards) for a hip-to-foot distance `r` (m), by the law
    /// of cosines; `None` outside [`Self::reach`].
    pub fn knee_angle(&self, r: f64) -> Option<f64> {
        let (l1, l2) = (self.thigh, self.shin);
        let c = (r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if c.is_finite() && (-1.0..=1.0).contains(&c) {
            Some(-libm::acos(c))
        } else {
            None
        }
    }

    /// Knee position relative to the hip, body frame (m).
    pub fn knee_from_hip(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let (s1, c1) = libm::sincos(q.y);
        rot_x(q.x) * Vector3::new(-self.thigh * s1, 0.0, -self.thigh * c1)
    }

    /// Foot (ball centre) relative to the hip, body frame (m), for plant joints `q`.
    pub fn foot_from_hip(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let (s1, c1) = libm::sincos(q.y);
        let (s12, c12) = libm::sincos(q.y + q.z);
        let w = Vector3::new(-self.thigh * s1 - self.shin * s12, 0.0, -self.thigh * c1 - self.shin * c12);
        rot_x(q.x) * w
    }

    /// Foot Jacobian `J_p = ∂d/∂q_p`, 3×3, columns frontal, sagittal, knee (body frame, m/rad).
    pub fn jacobian(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let (s1, c1) = libm::sincos(q.y);
        let (s12, c12) = libm::sincos(q.y + q.z);
        let rx = rot_x(q.x);
        let d = self.foot_from_hip(q);
        let col_a = Vector3::new(0.0, -d.z, d.y); // e_x × d
        let col_s =
            rx * Vector3::new(-self.thigh * c1 - self.shin * c12, 0.0, self.thigh * s1 + self.shin * s12);
        let col_k = rx * Vector3::new(-self.shin * c12, 0.0, self.shin * s12);
        Matrix3::from_columns(&[col_a, col_s, col_k])
    }

    /// Jacobian of the shin's material point at `offset` from the foot centre (body frame, m), e.g.
    /// the ball's contact point `offset = Rᵀ (0, 0, −radius)`: `J_p + [a_j × offset]` with the
    /// joint axes `a = (e_x, R_x(α) e_y, R_x(α) e_y)`. A force at the contact point maps to joint
    /// torques through this matrix, not through `J_p` (the ball is rigid with the shin).
    pub fn contact_jacobian(&self, q: &Vector3<f64>, offset: &Vector3<f64>) -> Matrix3<f64> {
        let mut j = self.jacobian(q);
        let a_y = rot_x(q.x) * Vector3::y();
        let axes = [Vector3::x(), a_y, a_y];
        for (k, a) in axes.iter().enumerate() {
            let c = j.column(k) + a.cross(offset);
            j.set_column(k, &c);
        }
        j
    }

    /// Plant joints → HROM leg coordinates `(φ, γ, r)` and rates, via the foot position and
    /// HROM's closed-form IK. Errors only at a singular posture (foot on the hip, φ = ±π/2).
    pub fn joints_to_hrom(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, Vector3<f64>), HromError> {
        let d = self.foot_from_hip(q);
        let qh = leg_ik_from_hip(&d, &permissive_limits())?;
        let d_dot = self.jacobian(q) * qd;
        let qhd = leg_rates_from_hip_velocity(&qh, &d_dot)
            .ok_or(HromError::Singular { what: "HROM leg Jacobian is singular" })?;
        Ok((qh, qhd))
    }

    /// HROM leg coordinates `(φ, γ, r)` and rates → plant joints (frontal = γ; knee from r by the
    /// law of cosines, bent backwards; sagittal = φ − β(θ_k)) and joint rates. A leg length outside
    /// [`Self::reach`] is [`HromError::OutOfReach`] (`joint: "r"`).
    pub fn hrom_to_joints(
        &self,
        qh: &Vector3<f64>,
        qhd: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, Vector3<f64>), HromError> {
        let (l1, l2) = (self.thigh, self.shin);
        let knee = self.knee_angle(qh.z).ok_or(HromError::OutOfReach { joint: "r", value: qh.z })?;
        let (sk, ck) = libm::sincos(knee);
        let beta = libm::atan2(l2 * sk, l1 + l2 * ck);
        let q = Vector3::new(qh.y, qh.x - beta, knee);
        let d_dot = foot_from_hip_jacobian(qh) * qhd;
        let qd = self
            .jacobian(&q)
            .try_inverse()
            .map(|inv| inv * d_dot)
            .ok_or(HromError::Singular { what: "knee-leg Jacobian is singular (straight knee)" })?;
        Ok((q, qd))
    }

    /// Joint-torque map at HROM leg coordinates `q = (φ, γ, r)`: the 3×3 `T` with `τ = T F` for a
    /// foot force `F` (body frame, N) → torques on the (frontal hip, sagittal hip, knee) (N·m),
    /// i.e. `T = J_pᵀ` of the knee leg realising `q` ([`Self::hrom_to_joints`]). With `q(θ)`:
    /// `γ = θ_f`, `φ = θ_s + β(θ_k)`, `r² = l₁² + l₂² + 2 l₁ l₂ cos θ_k`, it is
    /// `T = (∂q/∂θ)ᵀ D(q)ᵀ` with HROM's foot Jacobian `D` (the planner's joint-torque rows use it).
    /// `r` is clamped into the reach, so the map is finite for any finite `q`.
    pub fn torque_map(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let (l1, l2) = (self.thigh, self.shin);
        let r = q.z.clamp((l1 - l2).abs() + 1e-6, l1 + l2 - 1e-6);
        let c = ((r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        // knee angle θ_k = −acos(c) (bent backwards): sin θ_k = −√(1 − c²)
        let s = -libm::sqrt(1.0 - c * c);
        let dbeta = (l1 * l2 * c + l2 * l2) / (r * r);
        let dr = -l1 * l2 * s / r;
        // rows q = (φ, γ, r), columns θ = (frontal, sagittal, knee)
        let dq = Matrix3::new(0.0, 1.0, dbeta, 1.0, 0.0, 0.0, 0.0, 0.0, dr);
        dq.transpose() * foot_from_hip_jacobian(q).transpose()
    }

    /// The leg lengths `[lo, hi]` (m) both the joint box `p.limits.r` and the knee's reach allow
    /// (strictly inside [`Self::reach`]); never an empty interval: a box wholly beyond reach gives
    /// its end.
    pub fn length_range(&self, p: &Params) -> [f64; 2] {
        let [short, long] = self.reach();
        let lo = p.limits.r[0].max(short + 1e-6);
        [lo, p.limits.r[1].min(long - 1e-6).max(lo)]
    }

    /// Clamps the leg coordinates of `x` to the joint box `p.limits` and the leg length to what
    /// thigh and shin reach (the box may be configured wider). Knots of a plan respect the box;
    /// the cubic Hermite interpolation between them can overshoot it (measured: a thrust-less 50°
    /// crawl asked for a leg length beyond the thigh + shin reach).
    pub fn clamp_to_joint_box(&self, x: &mut State, p: &Params) {
        let lim = &p.limits;
        let [lo, hi] = self.length_range(p);
        for leg in 0..N_LEGS {
            let q = layout::leg_q(x, leg);
            let c = Vector3::new(
                q.x.clamp(lim.phi[0], lim.phi[1]),
                q.y.clamp(lim.gamma[0], lim.gamma[1]),
                q.z.clamp(lo, hi),
            );
            layout::set_leg_q(x, leg, &c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> KneeLeg {
        KneeLeg::from_params(&Params::husky())
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let g = leg();
        for q in [Vector3::new(0.1, 0.7, -1.4), Vector3::new(-0.4, -0.3, -0.6), Vector3::new(0.5, 1.9, -2.4)]
        {
            let j = g.jacobian(&q);
            for k in 0..3 {
                let mut dq = Vector3::zeros();
                dq[k] = 1e-6;
                let fd = (g.foot_from_hip(&(q + dq)) - g.foot_from_hip(&(q - dq))) / 2e-6;
                assert!((fd - j.column(k)).amax() < 1e-8, "col {k}: {fd} vs {}", j.column(k));
            }
        }
    }

    #[test]
    fn contact_jacobian_matches_the_shin_material_point() {
        let g = leg();
        let q0 = Vector3::new(0.2, 0.8, -1.3);
        let offset = Vector3::new(0.003, -0.004, -0.015);
        let rot_shin = |q: &Vector3<f64>| {
            let (s, c) = libm::sincos(q.y + q.z);
            rot_x(q.x) * Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
        };
        let body_offset = rot_shin(&q0).transpose() * offset;
        let point = |q: &Vector3<f64>| g.foot_from_hip(q) + rot_shin(q) * body_offset;
        let j = g.contact_jacobian(&q0, &offset);
        for k in 0..3 {
            let mut dq = Vector3::zeros();
            dq[k] = 1e-6;
            let fd = (point(&(q0 + dq)) - point(&(q0 - dq))) / 2e-6;
            assert!((fd - j.column(k)).amax() < 1e-8, "col {k}: {fd} vs {}", j.column(k));
        }
    }

    #[test]
    fn hrom_and_plant_feet_agree_and_round_trip() {
        let g = leg();
        let lim = JointLimits::default();
        let mut worst: f64 = 0.0;
        for i in 0..=8 {
            for j in 0..=8 {
                for k in 0..=8 {
                    let qh = Vector3::new(
                        lim.phi[0] + (lim.phi[1] - lim.phi[0]) * i as f64 / 8.0,
                        lim.gamma[0] + (lim.gamma[1] - lim.gamma[0]) * j as f64 / 8.0,
                        lim.r[0] + (lim.r[1] - lim.r[0]) * k as f64 / 8.0,
                    );
                    let qhd = Vector3::new(0.3, -0.2, 0.1);
                    let (q, qd) = g.hrom_to_joints(&qh, &qhd).unwrap();
                    let foot_h = super::super::foot_from_hip(&qh);
                    assert!((g.foot_from_hip(&q) - foot_h).amax() < 1e-12);
                    let (qh2, qhd2) = g.joints_to_hrom(&q, &qd).unwrap();
                    assert!((qh2 - qh).amax() < 1e-9 && (qhd2 - qhd).amax() < 1e-9);
                    let (q3, qd3) = g.hrom_to_joints(&qh2, &qhd2).unwrap();
                    worst = worst.max((q3 - q).amax()).max((qd3 - qd).amax());
                }
            }
        }
        assert!(worst < 1e-9, "joint → HROM → joint round trip error {worst}");
    }

    /// `T(q) f` equals `J_pᵀ f` of the plant joints that realise `q`.
    #[test]
    fn torque_map_is_the_transposed_plant_jacobian() {
        let g = leg();
        let f = Vector3::new(3.0, -2.0, 30.0);
        for qh in [Vector3::new(0.2, 0.1, 0.3), Vector3::new(-0.5, -0.3, 0.18), Vector3::new(0.9, 0.4, 0.37)]
        {
            let (q, _) = g.hrom_to_joints(&qh, &Vector3::zeros()).unwrap();
            let want = g.jacobian(&q).transpose() * f;
            assert!((g.torque_map(&qh) * f - want).amax() < 1e-9, "{qh}");
        }
    }

    #[test]
    fn unreachable_leg_length_is_an_error() {
        let g = leg();
        let e = g.hrom_to_joints(&Vector3::new(0.0, 0.0, 0.45), &Vector3::zeros());
        assert!(matches!(e, Err(HromError::OutOfReach { joint: "r", .. })));
        assert_eq!(g.knee_angle(0.45), None);
        assert_eq!(g.reach(), [0.0, 0.4]);
    }

    #[test]
    fn clamp_keeps_legs_in_box_and_reach() {
        let p = Params::husky();
        let mut x = State::zeros();
        layout::set_leg_q(&mut x, 0, &Vector3::new(2.0, -1.0, 0.5));
        layout::set_leg_q(&mut x, 1, &Vector3::new(0.1, 0.2, 0.3));
        leg().clamp_to_joint_box(&mut x, &p);
        assert_eq!(layout::leg_q(&x, 0), Vector3::new(1.2, -0.6, 0.38));
        assert_eq!(layout::leg_q(&x, 1), Vector3::new(0.1, 0.2, 0.3));
    }
}
