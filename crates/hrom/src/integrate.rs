//! Integrators for HROM-only simulation.
//!
//! | function | scheme | keeps R on SO(3) | use |
//! |---|---|---|---|
//! | [`euler_step`] | explicit Euler, paper Eq. 8 | no (first-order drift) | reference, paper fidelity |
//! | [`rk4_step`] | RK4 with Runge–Kutta–Munthe-Kaas on SO(3) | yes, to round-off | smooth inputs; with the ground model only with h ≤ 1e-6 s (stiff) |
//! | [`semi_implicit_step`] | semi-implicit Euler: ground friction and damping implicit in the body twist, rotation by the exponential map | yes | the ground model at h ≈ 1e-4 s |
//!
//! Where the ground model is used ([`Contact::GroundModel`] and [`semi_implicit_step`]) it
//! replaces `u_g` of the given input; `u_L` and `u_T` are taken from the input and held constant
//! over the step.
use crate::ground::{apply_ground, ground_force_jacobian};
use crate::kinematics::{foot_position, foot_velocity, leg_vector};
use crate::layout::{self, QD_L, Q_L, U_L};
use crate::so3::{dexp_inv, exp, skew};
use crate::{Input, Model, State};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Where the ground reaction forces of a step come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// `u_g` as given in the input (planned forces).
    FromInput,
    /// `u_g` from the compliant ground model (paper Eq. 7), re-evaluated at every stage.
    GroundModel,
}

/// Explicit Euler step of paper Eq. 8: `x_k+1 = x_k + h f_ROM(x_k, u_k)`, `u_g` from the input.
/// R is not re-projected: it drifts off SO(3) at O(h²) per step.
pub fn euler_step(m: &Model, x: &State, u: &Input, h: f64, out: &mut State) {
    let mut xd = State::zeros();
    m.f(x, u, &mut xd);
    *out = x + xd * h;
}

fn stage_derivative(m: &Model, x: &State, u: &Input, contact: Contact, xd: &mut State) {
    if contact == Contact::GroundModel {
        let mut ug = *u;
        apply_ground(&m.params, x, &mut ug);
        m.f(x, &ug, xd);
    } else {
        m.f(x, u, xd);
    }
}

/// One RK4 step (step `h`, s) with Runge–Kutta–Munthe-Kaas for the rotation: every stage is
/// `R_k exp([θ_s]×)` with `θ̇ = dexp⁻¹_θ(ω)`, so `R` stays on SO(3) to round-off and the scheme is
/// fourth order. All other entries use classical RK4.
pub fn rk4_step(m: &Model, x: &State, u: &Input, h: f64, contact: Contact, out: &mut State) {
    let r0 = layout::rotation(x);
    let mut ks = [State::zeros(); 4];
    let mut kth = [Vector3::zeros(); 4];
    let coeff = [0.0, 0.5, 0.5, 1.0];
    let mut xs = *x;
    for s in 0..4 {
        let mut theta = Vector3::zeros();
        if s > 0 {
            xs = x + ks[s - 1] * (h * coeff[s]);
            theta = kth[s - 1] * (h * coeff[s]);
            layout::set_rotation(&mut xs, &(r0 * exp(&theta)));
        }
        stage_derivative(m, &xs, u, contact, &mut ks[s]);
        kth[s] = dexp_inv(&theta, &layout::omega(&xs));
    }
    let incr = (ks[0] + ks[1] * 2.0 + ks[2] * 2.0 + ks[3]) * (h / 6.0);
    let theta = (kth[0] + kth[1] * 2.0 + kth[2] * 2.0 + kth[3]) * (h / 6.0);
    *out = x + incr;
    layout::set_rotation(out, &(r0 * exp(&theta)));
}

/// Semi-implicit Euler step (step `h`, s) for HROM on the compliant ground. The ground forces'
/// dependence on the body twist `V = (ṗ_b, ω_b)` — the stiff Stribeck friction and the normal
/// damping — is taken implicitly by one linearisation: `(M − h K) ΔV = h (F(V_k) + m g_S + u_T −
/// ω × Jω)` with `K = Σ_i B_i (∂f_i/∂ṗ_f) B_iᵀ`, `B_i = [I; [l_i]× Rᵀ]`. Positions then use the
/// new velocities (`p += h ṗ_b`, `R ← R exp(h [ω]×)`, `q̇ += h u_L`, `q += h q̇`). First order,
/// unconditionally stable for the friction terms; the spring `k1` (≈ 70 rad/s) stays explicit.
pub fn semi_implicit_step(m: &Model, x: &State, u: &Input, h: f64, out: &mut State) {
    let p = &m.params;
    let rot = layout::rotation(x);
    let w = layout::omega(x);
    let v = layout::velocity(x);
    let jd = p.inertia;
    // Right-hand side and stiffness in the 6-dimensional twist.
    let mut rhs = SVector::<f64, 6>::zeros();
    let mut kmat = SMatrix::<f64, 6, 6>::zeros();
    let force = m.gravity_s() * p.mass + layout::thrust(u);
    let gyro = -w.cross(&jd.component_mul(&w));
    rhs.fixed_rows_mut::<3>(0).copy_from(&force);
    rhs.fixed_rows_mut::<3>(3).copy_from(&gyro);
    for leg in 0..4 {
        let pf = foot_position(p, x, leg);
        let vf = foot_velocity(p, x, leg);
        let (f, _, dv) = ground_force_jacobian(&p.ground, &pf, &vf);
        let l = leg_vector(p, leg, &layout::leg_q(x, leg));
        let mut b = SMatrix::<f64, 6, 3>::zeros();
        b.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        b.fixed_view_mut::<3, 3>(3, 0).copy_from(&(skew(&l) * rot.transpose()));
        rhs += b * f;
        kmat += b * dv * b.transpose();
    }
    let mut mmat = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        mmat[(i, i)] = p.mass;
        mmat[(3 + i, 3 + i)] = jd[i];
    }
    let lhs = mmat - kmat * h;
    let dv = lhs.lu().solve(&(rhs * h)).unwrap_or_else(|| mmat.try_inverse().unwrap_or_default() * rhs * h);
    let v_new = v + dv.fixed_rows::<3>(0);
    let w_new = w + dv.fixed_rows::<3>(3);
    *out = *x;
    for i in 0..12 {
        out[QD_L + i] = x[QD_L + i] + h * u[U_L + i];
        out[Q_L + i] = x[Q_L + i] + h * out[QD_L + i];
    }
    layout::set_velocity(out, &v_new);
    layout::set_omega(out, &w_new);
    layout::set_position(out, &(layout::position(x) + v_new * h));
    layout::set_rotation(out, &(rot * exp(&(w_new * h))));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Params;

    #[test]
    fn rk4_is_fourth_order_in_free_flight() {
        let mut p = Params::husky();
        p.gravity = 0.0;
        let m = Model::new(p, 0.0).unwrap();
        let mut x0 = crate::layout::standing_state(&Vector3::new(0.0, 0.0, 0.3), 0.3);
        layout::set_omega(&mut x0, &Vector3::new(1.0, 2.0, 0.5));
        let run = |h: f64| {
            let mut x = x0;
            let mut y = State::zeros();
            for _ in 0..((1.0 / h).round() as usize) {
                rk4_step(&m, &x, &Input::zeros(), h, Contact::FromInput, &mut y);
                x = y;
            }
            x
        };
        let (a, b, c) = (run(0.02), run(0.01), run(0.005));
        let ratio = (a - b).norm() / (b - c).norm();
        assert!(ratio > 14.0 && ratio < 18.0, "convergence ratio {ratio} (expect ≈ 16)");
    }
}
