//! The legs slaved to the torso: HROM's legs are massless and every foot is prescribed at every
//! knot, so after each step the torso transcription puts them back on their targets.

use crate::horizon::Horizon;
use hrom::kinematics::{leg_ik_from_hip_clamped, leg_rates_from_hip_velocity};
use hrom::layout;
use hrom::{Input, State, N_LEGS};
use nalgebra::Vector3;

/// Slaves the legs of knots `1..n` of `(xs, us)` to their torso and the horizon's foot targets:
/// inverse kinematics clamped to the joint box, rates from the targets' velocity (central
/// differences, clamped to the rate limits), and `u_L` of every knot by central differences of
/// the rates (clamped to the acceleration limit).
pub(crate) fn slave_legs(hz: &Horizon, xs: &mut [State], us: &mut [Input]) {
    let (p, t, target) = (&hz.model.params, &hz.t, &hz.target);
    let n = xs.len();
    let lim = &p.limits;
    let rate = [lim.phi_rate, lim.gamma_rate, lim.r_rate];
    let span = |k: usize| (k.saturating_sub(1), (k + 1).min(n - 1));
    for k in 1..n {
        let (a, b) = span(k);
        let x = &mut xs[k];
        let r = layout::rotation(x);
        let pos = layout::position(x);
        let w = layout::omega(x);
        let v = layout::velocity(x);
        for leg in 0..N_LEGS {
            let rel = r.transpose() * (target[k][leg] - pos);
            let q = leg_ik_from_hip_clamped(&(rel - p.hip_offset[leg]), &p.limits);
            let cdot = (target[b][leg] - target[a][leg]) / (t[b] - t[a]);
            let d_dot = r.transpose() * (cdot - v) - w.cross(&rel);
            let mut qd = leg_rates_from_hip_velocity(&q, &d_dot).unwrap_or_else(Vector3::zeros);
            for i in 0..3 {
                qd[i] = qd[i].clamp(-rate[i], rate[i]);
            }
            layout::set_leg_q(x, leg, &q);
            layout::set_leg_qd(x, leg, &qd);
        }
    }
    for k in 0..n {
        let (a, b) = span(k);
        for leg in 0..N_LEGS {
            let acc = (layout::leg_qd(&xs[b], leg) - layout::leg_qd(&xs[a], leg)) / (t[b] - t[a]);
            layout::set_leg_accel(&mut us[k], leg, &acc.map(|a| a.clamp(-lim.accel, lim.accel)));
        }
    }
}
