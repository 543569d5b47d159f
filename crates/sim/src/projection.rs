//! The projection of a plant posture to the HROM state. The knee-leg geometry it goes through
//! (plant joints ↔ HROM leg coordinates) is [`hrom::kinematics::KneeLeg`].
#![allow(non_snake_case)]

use crate::error::SimError;
use hrom::kinematics::KneeLeg;
use hrom::{layout, HromError, State};
use nalgebra::{Matrix3, Vector3};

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
/// [`KneeLeg::joints_to_hrom`] (`q`/`qd`: plant joints per leg, frontal, sagittal, knee, and
/// rates); R, p_b (torso COM, S), ω_b (body) and ṗ_b (S) from the torso.
pub fn project_to_hrom(
    geom: &KneeLeg,
    torso: &TorsoState<'_>,
    q: &[Vector3<f64>; 4],
    qd: &[Vector3<f64>; 4],
    x: &mut State,
) -> Result<(), SimError> {
    for leg in 0..4 {
        let (qh, qhd) = geom.joints_to_hrom(&q[leg], &qd[leg]).map_err(|e| leg_error(e, leg))?;
        layout::set_leg_q(x, leg, &qh);
        layout::set_leg_qd(x, leg, &qhd);
    }
    layout::set_rotation(x, torso.rotation);
    layout::set_position(x, torso.position);
    layout::set_omega(x, torso.omega);
    layout::set_velocity(x, torso.velocity);
    Ok(())
}

/// A knee-leg mapping error of leg `leg` as a [`SimError::LegMapping`] (other model errors pass
/// through as [`SimError::Hrom`]).
pub(crate) fn leg_error(e: HromError, leg: usize) -> SimError {
    match e {
        HromError::OutOfReach { .. } => {
            SimError::LegMapping { leg, reason: "leg length r outside the reach of thigh and shin" }
        }
        HromError::Singular { what } => SimError::LegMapping { leg, reason: what },
        other => SimError::Hrom(other),
    }
}
