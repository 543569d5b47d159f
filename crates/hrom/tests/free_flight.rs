//! Free flight (no gravity, no forces): the SO(3) integrator conserves kinetic energy and the
//! angular momentum in S, and keeps R orthonormal. The explicit Euler step against paper Eq. 8
//! with `f_ROM` written out by hand.
use hrom::integrate::{rk4_step, Contact};
use hrom::layout;
use hrom::{Input, Model, Params, State};
use nalgebra::{Matrix3, Vector3};

#[test]
fn energy_and_momentum_conserved_over_10_s() {
    let mut p = Params::husky();
    p.gravity = 0.0;
    let m = Model::new(p, 0.0).unwrap();
    let mut x = layout::standing_state(&Vector3::new(0.1, -0.05, 0.3), 0.5);
    // Spin near the unstable intermediate axis (y) so that the attitude tumbles.
    layout::set_omega(&mut x, &Vector3::new(0.05, 3.0, 0.2));
    layout::set_velocity(&mut x, &Vector3::new(0.3, -0.1, 0.2));
    let e0 = m.kinetic_energy(&x);
    let l0 = m.angular_momentum_s(&x);
    let u = Input::zeros();
    let h = 1e-3;
    let mut next = State::zeros();
    let (mut de, mut dl, mut orth): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..10_000 {
        rk4_step(&m, &x, &u, h, Contact::FromInput, &mut next);
        x = next;
        let r = layout::rotation(&x);
        orth = orth.max((r.transpose() * r - Matrix3::identity()).norm());
        de = de.max((m.kinetic_energy(&x) - e0).abs() / e0);
        dl = dl.max((m.angular_momentum_s(&x) - l0).norm() / l0.norm());
    }
    // The intermediate-axis spin really did tumble the body.
    assert!((layout::rotation(&x) - Matrix3::identity()).norm() > 0.5);
    assert!(de < 1e-9, "relative energy error {de:e}");
    assert!(dl < 1e-9, "relative angular momentum error {dl:e}");
    assert!(orth < 1e-12, "‖RᵀR − I‖ = {orth:e}");
}

/// Paper Eq. 8, `x_k+1 = x_k + Δt f_ROM(x_k, u_k)`, against `f_ROM` written out here from the
/// paper's Eq. 1–6 entry by entry in scalars — not through [`Model::f`] or the crate's kinematics:
/// a general state (every leg at its own posture and rate, the body turned about all three axes,
/// moving and spinning) and a general input (joint accelerations, a force on every foot,
/// thrust) on a 17° slope.
///
/// The two differ only by round-off: `x + h ẋ` rounds to ½ ulp of `x` and the two `ẋ` differ by
/// a few ulp of their terms (|ẋ| ≤ 60 here, h |ẋ| ≤ 0.06), so the tolerance is 1e-14 absolute
/// (measured 0: the round-off of `ẋ` stays below the last bit of `x + h ẋ`).
#[test]
fn euler_step_matches_paper_eq8() {
    let p = Params::husky();
    let theta = 0.3;
    let h = 1e-3;
    let m = Model::new(p, theta).unwrap();
    let q = [[0.1, -0.05, 0.28], [-0.2, 0.07, 0.31], [0.15, 0.12, 0.25], [-0.1, -0.09, 0.30]];
    let qd = [[0.5, -0.3, 0.1], [-0.4, 0.2, -0.05], [0.3, 0.6, 0.2], [-0.7, -0.1, 0.0]];
    let ul = [[2.0, -1.0, 0.5], [-3.0, 0.4, 1.5], [1.0, 2.5, -0.8], [0.0, -2.0, 0.3]];
    let ug = [[-3.0, 1.0, 18.0], [-2.5, -0.5, 14.0], [-4.0, 0.7, 16.0], [-1.0, -1.2, 12.0]];
    let ut = [4.0, -1.0, 6.0];
    let (w, v, pb) = ([0.4, -0.7, 0.9], [0.15, -0.05, 0.02], [0.3, 0.1, 0.26]);
    let rot = hrom::so3::exp(&Vector3::new(0.2, -0.1, 0.3));
    let mut x = State::zeros();
    let mut u = Input::zeros();
    for leg in 0..4 {
        layout::set_leg_q(&mut x, leg, &Vector3::from(q[leg]));
        layout::set_leg_qd(&mut x, leg, &Vector3::from(qd[leg]));
        layout::set_leg_accel(&mut u, leg, &Vector3::from(ul[leg]));
        layout::set_grf(&mut u, leg, &Vector3::from(ug[leg]));
    }
    layout::set_rotation(&mut x, &rot);
    layout::set_position(&mut x, &Vector3::from(pb));
    layout::set_omega(&mut x, &Vector3::from(w));
    layout::set_velocity(&mut x, &Vector3::from(v));
    layout::set_thrust(&mut u, &Vector3::from(ut));

    // f_ROM by hand. R as a row-major array, r[i][j] = R_ij (body → S).
    let r: [[f64; 3]; 3] = core::array::from_fn(|i| core::array::from_fn(|j| rot[(i, j)]));
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    };
    let jd = [p.inertia.x, p.inertia.y, p.inertia.z];
    // Eq. 3, the rotational dynamics: J ω̇ = −ω × Jω + Σ_i l_i × (Rᵀ u_g,i), with the leg vector
    // of Eq. 1, l_i = l_h,i + R_x(γ) R_y(φ) (0, 0, −r) = l_h,i + (−r sφ, r sγ cφ, −r cγ cφ).
    let jw = [jd[0] * w[0], jd[1] * w[1], jd[2] * w[2]];
    let gyro = cross(w, jw);
    let mut tau = [-gyro[0], -gyro[1], -gyro[2]];
    let mut force = [0.0; 3];
    for leg in 0..4 {
        let [phi, gamma, len] = q[leg];
        let hip = p.hip_offset[leg];
        let l = [
            hip.x - len * phi.sin(),
            hip.y + len * gamma.sin() * phi.cos(),
            hip.z - len * gamma.cos() * phi.cos(),
        ];
        let f = ug[leg];
        let f_body: [f64; 3] = core::array::from_fn(|j| r[0][j] * f[0] + r[1][j] * f[1] + r[2][j] * f[2]);
        let t = cross(l, f_body);
        for k in 0..3 {
            tau[k] += t[k];
            force[k] += f[k];
        }
    }
    // Eq. 4, the translational dynamics in S: m p̈_b = m g_S + Σ u_g,i + u_T, g_S = g (−sin θ, 0,
    // −cos θ).
    let g_s = [-p.gravity * theta.sin(), 0.0, -p.gravity * theta.cos()];
    let acc: [f64; 3] = core::array::from_fn(|k| g_s[k] + (force[k] + ut[k]) / p.mass);
    // Eq. 2: Ṙ = R [ω]×.
    let wx = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
    let rdot: [[f64; 3]; 3] =
        core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| r[i][k] * wx[k][j]).sum()));

    // Eq. 8, entry by entry in the layout of Eq. 5: [q_L, q̇_L, vec(R) by columns, p_b, ω_b, ṗ_b].
    let mut want = [0.0; hrom::NX];
    for leg in 0..4 {
        for j in 0..3 {
            want[3 * leg + j] = q[leg][j] + h * qd[leg][j];
            want[12 + 3 * leg + j] = qd[leg][j] + h * ul[leg][j];
        }
    }
    for col in 0..3 {
        for row in 0..3 {
            want[24 + 3 * col + row] = r[row][col] + h * rdot[row][col];
        }
    }
    for k in 0..3 {
        want[33 + k] = pb[k] + h * v[k];
        want[36 + k] = w[k] + h * tau[k] / jd[k];
        want[39 + k] = v[k] + h * acc[k];
    }

    let mut next = State::zeros();
    hrom::integrate::euler_step(&m, &x, &u, h, &mut next);
    let mut worst: (f64, usize) = (0.0, 0);
    for (i, (a, b)) in next.iter().zip(want.iter()).enumerate() {
        if (a - b).abs() > worst.0 {
            worst = ((a - b).abs(), i);
        }
    }
    println!("Euler step against Eq. 8 by hand: largest difference {:.1e} at entry {}", worst.0, worst.1);
    assert!(worst.0 <= 1e-14, "entry {}: euler_step {} vs Eq. 8 {}", worst.1, next[worst.1], want[worst.1]);

    // And the step is first order: its distance from an RK4 step from the same state (local error
    // O(h⁵)) is the Euler local error ½ h² ẍ + O(h³), which falls 4× per halving of h.
    let gap = |h: f64| {
        let (mut e, mut r4) = (State::zeros(), State::zeros());
        hrom::integrate::euler_step(&m, &x, &u, h, &mut e);
        rk4_step(&m, &x, &u, h, Contact::FromInput, &mut r4);
        (e - r4).norm()
    };
    let ratios = [gap(4e-3) / gap(2e-3), gap(2e-3) / gap(1e-3)];
    println!("Euler − RK4 gap ratios per halving of h: {ratios:?}");
    for ratio in ratios {
        // ½ h² ẍ + O(h³): the ratio is 4 (1 + O(h)); measured 4.022 and 4.010 (the O(h) term
        // halving with h); a step of order p would give 2^(p+1)
        assert!((ratio - 4.0).abs() < 0.1, "gap ratio {ratio} (expect 4 for a first-order step)");
    }
}
