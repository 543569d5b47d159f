//! Free flight (no gravity, no forces): the SO(3) integrator conserves kinetic energy and the
//! angular momentum in S, and keeps R orthonormal.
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

#[test]
fn euler_step_matches_paper_eq8() {
    let m = Model::new(Params::husky(), 0.3).unwrap();
    let mut x = layout::standing_state(&Vector3::new(0.1, 0.0, 0.3), 0.26);
    layout::set_omega(&mut x, &Vector3::new(0.1, 0.2, 0.3));
    let mut u = Input::zeros();
    layout::set_thrust(&mut u, &Vector3::new(1.0, 2.0, 3.0));
    let mut xd = State::zeros();
    m.f(&x, &u, &mut xd);
    let mut next = State::zeros();
    hrom::integrate::euler_step(&m, &x, &u, 1e-3, &mut next);
    assert_eq!(next, x + xd * 1e-3);
}
