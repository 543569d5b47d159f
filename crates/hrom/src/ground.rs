//! Compliant ground with Stribeck friction (paper Eq. 7), for HROM-only simulation.
//!
//! A foot with `p_z > 0` feels nothing; otherwise
//! `f_z = max(0, −k1 p_z − k2 v_z)` and, for `j ∈ {x, y}`,
//! `f_j = −s(v_j) f_z tanh(v_j / v_eps) − μ_v v_j` with `s(v) = μ_c − (μ_c − μ_s) exp(−v²/v_s²)`.
//! The paper's `sgn` is smoothed by `tanh` so that the force is differentiable; the clamp keeps the
//! ground from pulling. Friction acts per axis as in the paper (diagonal sliding gives √2 μ f_z).
//!
//! The model is stiff: while a loaded foot is near rest, `∂f_j/∂v_j ≈ μ_s f_z / v_eps` (≈ 3e5 N·s/m
//! at 16 N), giving eigenvalues ~1e6 s⁻¹. Use [`crate::integrate::semi_implicit_step`] (h ≤ 1e-4 s)
//! or explicit RK4 with h ≤ 1e-6 s.
use crate::kinematics::{foot_position, foot_position_jacobian, foot_velocity, foot_velocity_jacobian};
use crate::layout::{set_grf, U_G};
use crate::params::{GroundParams, Params};
use crate::{Input, Jac3x, State, NX};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Stribeck coefficient `s(v)` and its derivative `ds/dv`.
#[inline]
fn stribeck(g: &GroundParams, v: f64) -> (f64, f64) {
    let e = libm::exp(-(v * v) / (g.v_s * g.v_s));
    let s = g.mu_c - (g.mu_c - g.mu_s) * e;
    let ds = (g.mu_c - g.mu_s) * e * 2.0 * v / (g.v_s * g.v_s);
    (s, ds)
}

/// Ground force on a foot at `p_f` moving with `v_f` (both S frame; m, m/s) → force (N, S).
#[inline]
pub fn ground_force(g: &GroundParams, p_f: &Vector3<f64>, v_f: &Vector3<f64>) -> Vector3<f64> {
    ground_force_jacobian(g, p_f, v_f).0
}

/// Ground force and its Jacobians `(f, ∂f/∂p_f, ∂f/∂v_f)`. At the kinks (`p_z = 0`, `f_z = 0`)
/// the Jacobian of the side that carries no force is returned.
pub fn ground_force_jacobian(
    g: &GroundParams,
    p_f: &Vector3<f64>,
    v_f: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let mut f = Vector3::zeros();
    let mut dp = Matrix3::zeros();
    let mut dv = Matrix3::zeros();
    if p_f.z > 0.0 {
        return (f, dp, dv);
    }
    let fz = -g.k1 * p_f.z - g.k2 * v_f.z;
    if fz <= 0.0 {
        return (f, dp, dv);
    }
    f.z = fz;
    dp[(2, 2)] = -g.k1;
    dv[(2, 2)] = -g.k2;
    for j in 0..2 {
        let v = v_f[j];
        let (s, ds) = stribeck(g, v);
        let th = libm::tanh(v / g.v_eps);
        f[j] = -s * fz * th - g.mu_v * v;
        // ∂f_j/∂v_j (f_z fixed) and the dependence through f_z.
        dv[(j, j)] = -fz * (ds * th + s * (1.0 - th * th) / g.v_eps) - g.mu_v;
        let dfj_dfz = -s * th;
        dp[(j, 2)] = dfj_dfz * -g.k1;
        dv[(j, 2)] = dfj_dfz * -g.k2;
    }
    (f, dp, dv)
}

/// Ground forces on all four feet for state `x` (N, S frame).
pub fn ground_forces(p: &Params, x: &State) -> [Vector3<f64>; 4] {
    core::array::from_fn(|leg| ground_force(&p.ground, &foot_position(p, x, leg), &foot_velocity(p, x, leg)))
}

/// Overwrites `u_g` in `u` with the ground model's forces for state `x`.
pub fn apply_ground(p: &Params, x: &State, u: &mut Input) {
    for (leg, f) in ground_forces(p, x).iter().enumerate() {
        set_grf(u, leg, f);
    }
}

/// `∂u_g/∂x` of the ground model, 12×NX (leg-major rows as in `u_g`).
pub fn ground_jacobian(p: &Params, x: &State, out: &mut SMatrix<f64, 12, NX>) {
    let mut jp = Jac3x::zeros();
    let mut jv = Jac3x::zeros();
    for leg in 0..4 {
        let pf = foot_position(p, x, leg);
        let vf = foot_velocity(p, x, leg);
        let (_, dp, dv) = ground_force_jacobian(&p.ground, &pf, &vf);
        foot_position_jacobian(p, x, leg, &mut jp);
        foot_velocity_jacobian(p, x, leg, &mut jv);
        let rows = dp * jp + dv * jv;
        out.fixed_view_mut::<3, NX>(3 * leg, 0).copy_from(&rows);
    }
}

/// Row offset of foot `leg`'s force in `u`.
pub const fn grf_index(leg: usize) -> usize {
    U_G + 3 * leg
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_force_in_the_air_or_pulling() {
        let g = GroundParams::default();
        assert_eq!(ground_force(&g, &Vector3::new(0.0, 0.0, 1e-3), &Vector3::zeros()), Vector3::zeros());
        // Penetrating but leaving fast: the clamp stops the ground from pulling.
        let f = ground_force(&g, &Vector3::new(0.0, 0.0, -1e-3), &Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(f, Vector3::zeros());
    }

    #[test]
    fn static_and_sliding_friction() {
        let g = GroundParams::default();
        let p = Vector3::new(0.0, 0.0, -2e-3);
        let fz = 16.0;
        // Near rest the coefficient is μ_s, sliding fast it is μ_c.
        let slow = ground_force(&g, &p, &Vector3::new(1e-3 * 0.01 + 5e-4, 0.0, 0.0));
        assert!((slow.z - fz).abs() < 1e-12);
        let fast = ground_force(&g, &p, &Vector3::new(0.1, 0.0, 0.0));
        assert!((fast.x + g.mu_c * fz).abs() < 1e-9);
        let s0 = stribeck(&g, 0.0).0;
        assert!((s0 - g.mu_s).abs() < 1e-15);
    }
}
