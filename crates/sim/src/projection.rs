//! Plant leg kinematics and the maps between plant joints and HROM leg coordinates.
//!
//! Plant leg `q_p = (α, θ_s, θ_k)`: frontal hip angle α about body x (proximal), sagittal hip
//! angle θ_s about the hip link's y axis, knee angle θ_k about the thigh's y axis (θ_k < 0: the knee
//! points backwards). Foot (sphere centre) relative to the hip, body frame:
//!
//! `d = R_x(α) [R_y(θ_s) (0, 0, −l₁) + R_y(θ_s + θ_k) (0, 0, −l₂)]`.
//!
//! The sagittal part equals `R_y(θ_s + β) (0, 0, −r)` with `r² = l₁² + l₂² + 2 l₁ l₂ cos θ_k` and
//! `β = atan2(l₂ sin θ_k, l₁ + l₂ cos θ_k)`, so HROM's `d = R_x(γ) R_y(φ) (0, 0, −r)` is met by
//! `γ = α`, `φ = θ_s + β`, `r = r(θ_k)`. The forward map (plant → HROM) goes through the foot
//! position and [`hrom::kinematics::leg_ik_from_hip`]; rates through the Jacobians:
//! `J_p(q_p) q̇_p = ḋ = D(q_H) q̇_H`.
#![allow(non_snake_case)]

use crate::error::SimError;
use hrom::kinematics::{foot_from_hip_jacobian, leg_ik_from_hip, leg_rates_from_hip_velocity};
use hrom::{layout, JointLimits, Params, State};
use nalgebra::{Matrix3, Vector3};

/// Link lengths of a plant leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegGeometry {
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

fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

impl LegGeometry {
    /// The leg of the given HROM parameters (`thigh_length`, `shin_length`).
    pub fn from_params(p: &Params) -> Self {
        Self { thigh: p.thigh_length, shin: p.shin_length }
    }

    /// Knee position relative to the hip, body frame (m).
    pub fn knee_from_hip(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let (s1, c1) = q.y.sin_cos();
        rot_x(q.x) * Vector3::new(-self.thigh * s1, 0.0, -self.thigh * c1)
    }

    /// Foot (sphere centre) relative to the hip, body frame (m), for plant joints `q`.
    pub fn foot_from_hip(&self, q: &Vector3<f64>) -> Vector3<f64> {
        let (s1, c1) = q.y.sin_cos();
        let (s12, c12) = (q.y + q.z).sin_cos();
        let w = Vector3::new(-self.thigh * s1 - self.shin * s12, 0.0, -self.thigh * c1 - self.shin * c12);
        rot_x(q.x) * w
    }

    /// Foot Jacobian `J_p = ∂d/∂q_p`, 3×3, columns frontal, sagittal, knee (body frame, m/rad).
    pub fn jacobian(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let (s1, c1) = q.y.sin_cos();
        let (s12, c12) = (q.y + q.z).sin_cos();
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
    ) -> Result<(Vector3<f64>, Vector3<f64>), SimError> {
        let d = self.foot_from_hip(q);
        let qh = leg_ik_from_hip(&d, &permissive_limits())?;
        let d_dot = self.jacobian(q) * qd;
        let qhd = leg_rates_from_hip_velocity(&qh, &d_dot)
            .ok_or(SimError::LegMapping { leg: usize::MAX, reason: "HROM leg Jacobian is singular" })?;
        Ok((qh, qhd))
    }

    /// HROM leg coordinates `(φ, γ, r)` and rates → plant joints (frontal = γ; knee from r by the
    /// law of cosines, bent backwards; sagittal = φ − β(θ_k)) and joint rates.
    pub fn hrom_to_joints(
        &self,
        qh: &Vector3<f64>,
        qhd: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, Vector3<f64>), SimError> {
        let (l1, l2) = (self.thigh, self.shin);
        let r = qh.z;
        let c = (r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !c.is_finite() || !(-1.0..=1.0).contains(&c) {
            return Err(SimError::LegMapping {
                leg: usize::MAX,
                reason: "leg length r outside the reach of thigh and shin",
            });
        }
        let knee = -c.acos();
        let beta = (l2 * knee.sin()).atan2(l1 + l2 * knee.cos());
        let q = Vector3::new(qh.y, qh.x - beta, knee);
        let d_dot = foot_from_hip_jacobian(qh) * qhd;
        let qd = self.jacobian(&q).try_inverse().map(|inv| inv * d_dot).ok_or(SimError::LegMapping {
            leg: usize::MAX,
            reason: "plant leg Jacobian is singular (straight knee)",
        })?;
        Ok((q, qd))
    }
}

/// The torso part of a plant state, borrowed for [`project_to_hrom`].
pub struct TorsoState<'a> {
    /// Torso attitude `R` (body → S).
    pub rotation: &'a Matrix3<f64>,
    /// Torso COM position in S (m).
    pub position: &'a Vector3<f64>,
    /// Torso angular velocity, body frame (rad/s).
    pub omega: &'a Vector3<f64>,
    /// Torso COM velocity in S (m/s).
    pub velocity: &'a Vector3<f64>,
}

/// Writes the HROM state of a plant posture into `x`: legs through
/// [`LegGeometry::joints_to_hrom`] (`q`/`qd`: plant joints per leg, frontal, sagittal, knee, and
/// rates); R, p_b (torso COM, S), ω_b (body) and ṗ_b (S) from the torso.
pub fn project_to_hrom(
    geom: &LegGeometry,
    torso: &TorsoState<'_>,
    q: &[Vector3<f64>; 4],
    qd: &[Vector3<f64>; 4],
    x: &mut State,
) -> Result<(), SimError> {
    for leg in 0..4 {
        let (qh, qhd) = geom.joints_to_hrom(&q[leg], &qd[leg]).map_err(|e| with_leg(e, leg))?;
        layout::set_leg_q(x, leg, &qh);
        layout::set_leg_qd(x, leg, &qhd);
    }
    layout::set_rotation(x, torso.rotation);
    layout::set_position(x, torso.position);
    layout::set_omega(x, torso.omega);
    layout::set_velocity(x, torso.velocity);
    Ok(())
}

/// Puts the leg index into a [`SimError::LegMapping`].
pub(crate) fn with_leg(e: SimError, leg: usize) -> SimError {
    match e {
        SimError::LegMapping { reason, .. } => SimError::LegMapping { leg, reason },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> LegGeometry {
        LegGeometry::from_params(&Params::husky())
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let g = geom();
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
        let g = geom();
        let q0 = Vector3::new(0.2, 0.8, -1.3);
        let offset = Vector3::new(0.003, -0.004, -0.015);
        let rot_shin = |q: &Vector3<f64>| {
            let (s, c) = (q.y + q.z).sin_cos();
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
        let g = geom();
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
                    let foot_h = hrom::kinematics::foot_from_hip(&qh);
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

    #[test]
    fn unreachable_leg_length_is_an_error() {
        let g = geom();
        let e = g.hrom_to_joints(&Vector3::new(0.0, 0.0, 0.45), &Vector3::zeros());
        assert!(matches!(e, Err(SimError::LegMapping { .. })));
    }
}
