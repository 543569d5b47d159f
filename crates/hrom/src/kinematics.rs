//! Leg kinematics of HROM (paper Eq. 1): foot positions and velocities, their Jacobians, and the
//! closed-form inverse kinematics.
//!
//! Foot relative to the hip, body frame: `d(q) = R_x(γ) R_y(φ) [0, 0, −r]ᵀ
//! = (−r sin φ, r sin γ cos φ, −r cos γ cos φ)`. Leg vector from the COM: `l_i = l_h,i + d(q_i)`.
//! Foot in S: `p_f,i = p_b + R l_i`; velocity `ṗ_f,i = ṗ_b + R (ω × l_i + D_i q̇_i)` with
//! `D_i = ∂d/∂q_i`.
use crate::error::{check_all_finite, HromError};
use crate::layout::{self, OMEGA, P_B, QD_L, Q_L, R, V_B};
use crate::params::{JointLimits, Params};
use crate::so3::skew;
use crate::{Jac3x, State};
use nalgebra::{Matrix3, Vector3};

pub mod knee;
pub use knee::KneeLeg;

/// Largest down-slope foothold shift of the stance lean (m; [`lean_shift`]).
pub const MAX_LEAN_SHIFT: f64 = 0.2;
/// Share of the leg's length limit `r_max` that a leaned stance leg may use (–): the rest is left
/// for the stride and the body's motion.
pub const LEAN_REACH: f64 = 0.9;

/// Down-slope foothold shift of the stance lean λ (`lean`, –) for a COM height `height` (m) on a
/// slope of `slope_rad` (rad, along x; negative walking down) (m, ≤ 0 along x for θ > 0):
/// `−λ h tan θ`, the offset of the COM's gravity line, limited to [`MAX_LEAN_SHIFT`] and to what
/// keeps a leaned leg within [`LEAN_REACH`] of `r_max` at the hip height `h + z_hip`. Continuous
/// in θ: from where the limit applies up to walls and overhangs (θ ≥ 90°, where no support lies
/// under the COM) the shift stays at the limit. The planner places footholds with it; the
/// onboard estimator looks up where a swinging foot will land with it.
pub fn lean_shift(lean: f64, height: f64, slope_rad: f64, params: &Params) -> f64 {
    if lean == 0.0 {
        return 0.0;
    }
    if slope_rad < 0.0 {
        // walking down: the COM's gravity line meets the ground ahead, the mirror image
        return -lean_shift(lean, height, -slope_rad, params);
    }
    let hip = height + params.hip_offset[0].z;
    let reach = LEAN_REACH * params.limits.r[1];
    let limit = MAX_LEAN_SHIFT.min(libm::sqrt((reach * reach - hip * hip).max(0.0)));
    if slope_rad >= core::f64::consts::FRAC_PI_2 {
        return -limit;
    }
    -(lean * height * libm::tan(slope_rad)).min(limit)
}

/// Sines and cosines of one leg's angles, computed once and shared by the kinematic quantities.
#[derive(Debug, Clone, Copy)]
pub struct LegTrig {
    /// sin φ, cos φ, sin γ, cos γ.
    pub sp: f64,
    /// cos φ.
    pub cp: f64,
    /// sin γ.
    pub sg: f64,
    /// cos γ.
    pub cg: f64,
    /// Leg length r (m).
    pub r: f64,
}

impl LegTrig {
    /// Evaluates the trigonometry of `q = (φ, γ, r)`.
    #[inline]
    pub fn new(q: &Vector3<f64>) -> Self {
        let (sp, cp) = libm::sincos(q.x);
        let (sg, cg) = libm::sincos(q.y);
        Self { sp, cp, sg, cg, r: q.z }
    }

    /// `d = R_x(γ) R_y(φ) [0, 0, −r]ᵀ`, body frame (m).
    #[inline]
    pub fn foot(&self) -> Vector3<f64> {
        let Self { sp, cp, sg, cg, r } = *self;
        Vector3::new(-r * sp, r * sg * cp, -r * cg * cp)
    }

    /// `D = ∂d/∂(φ, γ, r)`, columns φ, γ, r.
    #[inline]
    pub fn jacobian(&self) -> Matrix3<f64> {
        let Self { sp, cp, sg, cg, r } = *self;
        Matrix3::new(
            -r * cp,
            0.0,
            -sp,
            -r * sg * sp,
            r * cg * cp,
            sg * cp,
            r * cg * sp,
            r * sg * cp,
            -cg * cp,
        )
    }
}

/// Foot position relative to the hip, body frame: `R_x(γ) R_y(φ) [0, 0, −r]ᵀ` (m).
#[inline]
pub fn foot_from_hip(q: &Vector3<f64>) -> Vector3<f64> {
    LegTrig::new(q).foot()
}

/// `D = ∂d/∂(φ, γ, r)`, 3×3 with columns φ, γ, r.
#[inline]
pub fn foot_from_hip_jacobian(q: &Vector3<f64>) -> Matrix3<f64> {
    LegTrig::new(q).jacobian()
}

/// `∂(D q̇)/∂q`, 3×3: the derivative of the leg's relative foot velocity with respect to `q`.
#[inline]
pub fn foot_from_hip_rate_jacobian(q: &Vector3<f64>, qd: &Vector3<f64>) -> Matrix3<f64> {
    let LegTrig { sp, cp, sg, cg, r } = LegTrig::new(q);
    let (a, b, c) = (qd.x, qd.y, qd.z);
    // D q̇ = ( −r cφ a − sφ c,
    //         −r sγ sφ a + r cγ cφ b + sγ cφ c,
    //          r cγ sφ a + r sγ cφ b − cγ cφ c )
    Matrix3::new(
        r * sp * a - cp * c,
        0.0,
        -cp * a,
        -r * sg * cp * a - r * cg * sp * b - sg * sp * c,
        -r * cg * sp * a - r * sg * cp * b + cg * cp * c,
        -sg * sp * a + cg * cp * b,
        r * cg * cp * a - r * sg * sp * b + cg * sp * c,
        -r * sg * sp * a + r * cg * cp * b + sg * cp * c,
        cg * sp * a + sg * cp * b,
    )
}

/// Leg vector `l_i = l_h,i + d(q_i)` from the COM to the foot, body frame (m).
#[inline]
pub fn leg_vector(p: &Params, leg: usize, q: &Vector3<f64>) -> Vector3<f64> {
    p.hip_offset[leg] + foot_from_hip(q)
}

/// Foot position `p_f,i = p_b + R l_i` in S (m).
#[inline]
pub fn foot_position(p: &Params, x: &State, leg: usize) -> Vector3<f64> {
    let l = leg_vector(p, leg, &layout::leg_q(x, leg));
    layout::position(x) + layout::rotation(x) * l
}

/// Foot velocity `ṗ_f,i = ṗ_b + R (ω × l_i + D_i q̇_i)` in S (m/s).
#[inline]
pub fn foot_velocity(p: &Params, x: &State, leg: usize) -> Vector3<f64> {
    let trig = LegTrig::new(&layout::leg_q(x, leg));
    let l = p.hip_offset[leg] + trig.foot();
    let rel = layout::omega(x).cross(&l) + trig.jacobian() * layout::leg_qd(x, leg);
    layout::velocity(x) + layout::rotation(x) * rel
}

/// `∂p_f,i/∂x`, 3×NX. Nonzero blocks: q_i, vec(R), p_b.
pub fn foot_position_jacobian(p: &Params, x: &State, leg: usize, out: &mut Jac3x) {
    out.as_mut_slice().fill(0.0);
    let trig = LegTrig::new(&layout::leg_q(x, leg));
    let l = p.hip_offset[leg] + trig.foot();
    let rot = layout::rotation(x);
    out.fixed_view_mut::<3, 3>(0, Q_L + 3 * leg).copy_from(&(rot * trig.jacobian()));
    // R l = Σ_j l_j c_j → ∂/∂c_j = l_j I.
    for j in 0..3 {
        out.fixed_view_mut::<3, 3>(0, R + 3 * j).copy_from(&(Matrix3::identity() * l[j]));
    }
    out.fixed_view_mut::<3, 3>(0, P_B).copy_from(&Matrix3::identity());
}

/// `∂ṗ_f,i/∂x`, 3×NX. Nonzero blocks: q_i, q̇_i, vec(R), ω_b, ṗ_b.
pub fn foot_velocity_jacobian(p: &Params, x: &State, leg: usize, out: &mut Jac3x) {
    out.as_mut_slice().fill(0.0);
    let q = layout::leg_q(x, leg);
    let qd = layout::leg_qd(x, leg);
    let trig = LegTrig::new(&q);
    let l = p.hip_offset[leg] + trig.foot();
    let w = layout::omega(x);
    let rot = layout::rotation(x);
    let d = trig.jacobian();
    let rel = w.cross(&l) + d * qd;
    // ∂rel/∂q = [ω]× D + ∂(D q̇)/∂q
    let drel_dq = skew(&w) * d + foot_from_hip_rate_jacobian(&q, &qd);
    out.fixed_view_mut::<3, 3>(0, Q_L + 3 * leg).copy_from(&(rot * drel_dq));
    out.fixed_view_mut::<3, 3>(0, QD_L + 3 * leg).copy_from(&(rot * d));
    for j in 0..3 {
        out.fixed_view_mut::<3, 3>(0, R + 3 * j).copy_from(&(Matrix3::identity() * rel[j]));
    }
    // ω × l = −[l]× ω
    out.fixed_view_mut::<3, 3>(0, OMEGA).copy_from(&(-(rot * skew(&l))));
    out.fixed_view_mut::<3, 3>(0, V_B).copy_from(&Matrix3::identity());
}

/// Round-off allowance of the joint-box checks in the inverse kinematics (rad or m).
pub const IK_TOL: f64 = 1e-9;

/// Closed-form inverse of [`foot_from_hip`]: foot relative to the hip (body frame, m) →
/// `(φ, γ, r)`, with `φ ∈ [−π/2, π/2]`. Errors if the result leaves the joint box.
pub fn leg_ik_from_hip(d: &Vector3<f64>, limits: &JointLimits) -> Result<Vector3<f64>, HromError> {
    check_all_finite("foot target", d.as_slice())?;
    let r = d.norm();
    if r < limits.r[0] - IK_TOL || r > limits.r[1] + IK_TOL {
        return Err(HromError::OutOfReach { joint: "r", value: r });
    }
    let (phi, gamma) = ik_angles(d, r);
    if phi < limits.phi[0] - IK_TOL || phi > limits.phi[1] + IK_TOL {
        return Err(HromError::OutOfReach { joint: "phi", value: phi });
    }
    if gamma < limits.gamma[0] - IK_TOL || gamma > limits.gamma[1] + IK_TOL {
        return Err(HromError::OutOfReach { joint: "gamma", value: gamma });
    }
    Ok(Vector3::new(phi, gamma, r))
}

/// The angles `(φ, γ)` of [`foot_from_hip`]'s inverse for a foot at `d` with length `r` (m).
#[inline]
fn ik_angles(d: &Vector3<f64>, r: f64) -> (f64, f64) {
    (libm::asin((-d.x / r).clamp(-1.0, 1.0)), libm::atan2(d.y, -d.z))
}

/// [`leg_ik_from_hip`] that never fails: each of `(φ, γ, r)` clamped to its joint box instead of
/// an error (the same result inside the box, round-off on its faces clamped onto them; a finite
/// `d` gives a finite result).
pub fn leg_ik_from_hip_clamped(d: &Vector3<f64>, limits: &JointLimits) -> Vector3<f64> {
    let r = d.norm();
    let (phi, gamma) = ik_angles(d, r.max(1e-9));
    Vector3::new(
        phi.clamp(limits.phi[0], limits.phi[1]),
        gamma.clamp(limits.gamma[0], limits.gamma[1]),
        r.clamp(limits.r[0], limits.r[1]),
    )
}

/// Inverse kinematics of leg `leg`: foot position from the COM in the body frame (m) → `(φ, γ, r)`.
pub fn leg_ik(p: &Params, leg: usize, foot_from_com: &Vector3<f64>) -> Result<Vector3<f64>, HromError> {
    leg_ik_from_hip(&(foot_from_com - p.hip_offset[leg]), &p.limits)
}

/// Inverse kinematics from a foot position in S for the body pose in `x` (m) → `(φ, γ, r)`.
pub fn leg_ik_world(
    p: &Params,
    x: &State,
    leg: usize,
    foot_s: &Vector3<f64>,
) -> Result<Vector3<f64>, HromError> {
    let rel = layout::rotation(x).transpose() * (foot_s - layout::position(x));
    leg_ik(p, leg, &rel)
}

/// Leg rates `q̇_i` that produce a foot velocity relative to the hip `d_dot` (body frame, m/s):
/// solves `D(q) q̇ = ḋ`. `None` at a singular posture (r ≈ 0 or φ = ±π/2).
pub fn leg_rates_from_hip_velocity(q: &Vector3<f64>, d_dot: &Vector3<f64>) -> Option<Vector3<f64>> {
    foot_from_hip_jacobian(q).try_inverse().map(|inv| inv * d_dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_inverts_fk_over_the_box() {
        let lim = JointLimits::default();
        let mut worst: f64 = 0.0;
        for i in 0..=12 {
            for j in 0..=12 {
                for k in 0..=6 {
                    let q = Vector3::new(
                        lim.phi[0] + (lim.phi[1] - lim.phi[0]) * i as f64 / 12.0,
                        lim.gamma[0] + (lim.gamma[1] - lim.gamma[0]) * j as f64 / 12.0,
                        lim.r[0] + (lim.r[1] - lim.r[0]) * k as f64 / 6.0,
                    );
                    let back = leg_ik_from_hip(&foot_from_hip(&q), &lim).unwrap();
                    worst = worst.max((back - q).amax());
                    // equal inside the box; on its faces round-off is clamped exactly onto it
                    assert!((leg_ik_from_hip_clamped(&foot_from_hip(&q), &lim) - back).amax() <= IK_TOL);
                }
            }
        }
        assert!(worst < 1e-12, "worst IK error {worst}");
    }

    /// Beyond reach the clamped IK keeps the direction and clamps the length (and the angles).
    #[test]
    fn clamped_ik_clamps_instead_of_failing() {
        let lim = JointLimits::default();
        let q = leg_ik_from_hip_clamped(&Vector3::new(0.0, 0.0, -0.5), &lim);
        assert_eq!(q, Vector3::new(0.0, 0.0, lim.r[1]));
        let q = leg_ik_from_hip_clamped(&Vector3::new(0.0, 0.3, -0.01), &lim);
        assert_eq!(q.y, lim.gamma[1]);
        assert!(leg_ik_from_hip_clamped(&Vector3::zeros(), &lim).iter().all(|v| v.is_finite()));
    }

    #[test]
    fn ik_rejects_unreachable_targets() {
        let lim = JointLimits::default();
        assert!(matches!(
            leg_ik_from_hip(&Vector3::new(0.0, 0.0, -0.5), &lim),
            Err(HromError::OutOfReach { joint: "r", .. })
        ));
        assert!(matches!(
            leg_ik_from_hip(&Vector3::new(0.0, 0.0, -0.05), &lim),
            Err(HromError::OutOfReach { joint: "r", .. })
        ));
        assert!(matches!(
            leg_ik_from_hip(&Vector3::new(0.0, 0.25, -0.1), &lim),
            Err(HromError::OutOfReach { joint: "gamma", .. })
        ));
        assert!(matches!(
            leg_ik_from_hip(&Vector3::new(0.0, 0.0, 0.3), &lim),
            Err(HromError::OutOfReach { .. })
        ));
        assert!(matches!(
            leg_ik_from_hip(&Vector3::new(f64::NAN, 0.0, -0.3), &lim),
            Err(HromError::NonFinite { .. })
        ));
    }
}
