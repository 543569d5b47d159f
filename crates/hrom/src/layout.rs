//! Index layout of the state `x` (paper Eq. 5) and the input `u`, with named accessors.
//!
//! ```text
//! x = [ q_L (12) | q̇_L (12) | vec(R) (9, columns of R stacked) | p_b (3, S) | ω_b (3, body) | ṗ_b (3, S) ]
//! u = [ u_L = q̈_L (12) | u_g (12, force of the ground on foot i, S frame, leg-major x,y,z) | u_T (3, S) ]
//! ```
//! `q_L = [φ_0, γ_0, r_0, φ_1, γ_1, r_1, …]`: sagittal angle (rad), frontal angle (rad), length (m).
use crate::{Input, State};
use nalgebra::{Matrix3, Vector3};

/// Offset of `q_L` in `x`.
pub const Q_L: usize = 0;
/// Offset of `q̇_L` in `x`.
pub const QD_L: usize = 12;
/// Offset of `vec(R)` (columns of R stacked) in `x`.
pub const R: usize = 24;
/// Offset of the COM position `p_b` (S frame, m) in `x`.
pub const P_B: usize = 33;
/// Offset of the body angular velocity `ω_b` (body frame, rad/s) in `x`.
pub const OMEGA: usize = 36;
/// Offset of the COM velocity `ṗ_b` (S frame, m/s) in `x`.
pub const V_B: usize = 39;
/// Offset of the joint accelerations `u_L` in `u`.
pub const U_L: usize = 0;
/// Offset of the ground reaction forces `u_g` (S frame, N) in `u`.
pub const U_G: usize = 12;
/// Offset of the thrust `u_T` (S frame, N) in `u`.
pub const U_T: usize = 24;

#[inline]
fn get3<const N: usize>(v: &nalgebra::SVector<f64, N>, i: usize) -> Vector3<f64> {
    Vector3::new(v[i], v[i + 1], v[i + 2])
}

#[inline]
fn set3<const N: usize>(v: &mut nalgebra::SVector<f64, N>, i: usize, a: &Vector3<f64>) {
    v[i] = a.x;
    v[i + 1] = a.y;
    v[i + 2] = a.z;
}

/// Leg coordinates `(φ_i, γ_i, r_i)` of leg `leg` (rad, rad, m).
#[inline]
pub fn leg_q(x: &State, leg: usize) -> Vector3<f64> {
    assert!(leg < 4);
    get3(x, Q_L + 3 * leg)
}
/// Sets `(φ_i, γ_i, r_i)`.
#[inline]
pub fn set_leg_q(x: &mut State, leg: usize, q: &Vector3<f64>) {
    assert!(leg < 4);
    set3(x, Q_L + 3 * leg, q)
}
/// Leg rates `(φ̇_i, γ̇_i, ṙ_i)` (rad/s, rad/s, m/s).
#[inline]
pub fn leg_qd(x: &State, leg: usize) -> Vector3<f64> {
    assert!(leg < 4);
    get3(x, QD_L + 3 * leg)
}
/// Sets `(φ̇_i, γ̇_i, ṙ_i)`.
#[inline]
pub fn set_leg_qd(x: &mut State, leg: usize, qd: &Vector3<f64>) {
    assert!(leg < 4);
    set3(x, QD_L + 3 * leg, qd)
}
/// Rotation `R` (body → S) read from `vec(R)`.
#[inline]
pub fn rotation(x: &State) -> Matrix3<f64> {
    Matrix3::from_column_slice(&x.as_slice()[R..R + 9])
}
/// Writes `vec(R)`.
#[inline]
pub fn set_rotation(x: &mut State, r: &Matrix3<f64>) {
    x.as_mut_slice()[R..R + 9].copy_from_slice(r.as_slice());
}
/// COM position `p_b` in S (m).
#[inline]
pub fn position(x: &State) -> Vector3<f64> {
    get3(x, P_B)
}
/// Sets `p_b` (m, S).
#[inline]
pub fn set_position(x: &mut State, p: &Vector3<f64>) {
    set3(x, P_B, p)
}
/// Body angular velocity `ω_b` (rad/s, body frame).
#[inline]
pub fn omega(x: &State) -> Vector3<f64> {
    get3(x, OMEGA)
}
/// Sets `ω_b` (rad/s, body frame).
#[inline]
pub fn set_omega(x: &mut State, w: &Vector3<f64>) {
    set3(x, OMEGA, w)
}
/// COM velocity `ṗ_b` (m/s, S).
#[inline]
pub fn velocity(x: &State) -> Vector3<f64> {
    get3(x, V_B)
}
/// Sets `ṗ_b` (m/s, S).
#[inline]
pub fn set_velocity(x: &mut State, v: &Vector3<f64>) {
    set3(x, V_B, v)
}
/// Joint accelerations `q̈` of leg `leg`.
#[inline]
pub fn leg_accel(u: &Input, leg: usize) -> Vector3<f64> {
    assert!(leg < 4);
    get3(u, U_L + 3 * leg)
}
/// Sets the joint accelerations of leg `leg`.
#[inline]
pub fn set_leg_accel(u: &mut Input, leg: usize, a: &Vector3<f64>) {
    assert!(leg < 4);
    set3(u, U_L + 3 * leg, a)
}
/// Ground reaction force on foot `leg` (N, S frame).
#[inline]
pub fn grf(u: &Input, leg: usize) -> Vector3<f64> {
    assert!(leg < 4);
    get3(u, U_G + 3 * leg)
}
/// Sets the ground reaction force on foot `leg` (N, S frame).
#[inline]
pub fn set_grf(u: &mut Input, leg: usize, f: &Vector3<f64>) {
    assert!(leg < 4);
    set3(u, U_G + 3 * leg, f)
}
/// Thrust `u_T` (N, S frame).
#[inline]
pub fn thrust(u: &Input) -> Vector3<f64> {
    get3(u, U_T)
}
/// Sets the thrust `u_T` (N, S frame).
#[inline]
pub fn set_thrust(u: &mut Input, t: &Vector3<f64>) {
    set3(u, U_T, t)
}

/// A state standing still at the origin of S with `R = I`, every leg at `q`, COM at `height`.
pub fn standing_state(q: &Vector3<f64>, height: f64) -> State {
    let mut x = State::zeros();
    for leg in 0..4 {
        set_leg_q(&mut x, leg, q);
    }
    set_rotation(&mut x, &Matrix3::identity());
    set_position(&mut x, &Vector3::new(0.0, 0.0, height));
    x
}
