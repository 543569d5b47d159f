//! HROM hot paths: f_ROM, both analytic Jacobians, the ground model, one integrator step.
use criterion::{criterion_group, criterion_main, Criterion};
use hrom::ground::{apply_ground, ground_jacobian};
use hrom::integrate::{rk4_step, semi_implicit_step, Contact};
use hrom::{layout, Dfdu, Dfdx, Input, Model, Params, State, NX};
use nalgebra::{SMatrix, Vector3};
use std::hint::black_box;

fn sample() -> (Model, State, Input) {
    let p = Params::husky();
    let m = Model::new(p, 45f64.to_radians()).unwrap();
    let mut x = layout::standing_state(&Vector3::new(0.1, 0.05, 0.3), p.nominal_height() - 0.002);
    layout::set_omega(&mut x, &Vector3::new(0.1, -0.2, 0.05));
    layout::set_velocity(&mut x, &Vector3::new(0.15, 0.0, 0.01));
    let u = Input::from_fn(|i, _| (i as f64 * 0.37).sin() * 10.0);
    (m, x, u)
}

fn bench(c: &mut Criterion) {
    let (m, x, u) = sample();
    let mut xd = State::zeros();
    c.bench_function("hrom/f_rom", |b| b.iter(|| m.f(black_box(&x), black_box(&u), &mut xd)));
    let mut a = Box::new(Dfdx::zeros());
    let mut bu = Box::new(Dfdu::zeros());
    c.bench_function("hrom/jacobians (dfdx + dfdu)", |b| {
        b.iter(|| m.jacobians(black_box(&x), black_box(&u), &mut a, &mut bu))
    });
    let mut ug = u;
    c.bench_function("hrom/ground_model (4 feet)", |b| {
        b.iter(|| apply_ground(&m.params, black_box(&x), &mut ug))
    });
    let mut g = Box::new(SMatrix::<f64, 12, NX>::zeros());
    c.bench_function("hrom/ground_jacobian (12x42)", |b| {
        b.iter(|| ground_jacobian(&m.params, black_box(&x), &mut g))
    });
    let mut next = State::zeros();
    c.bench_function("hrom/rk4_step (SO(3), planned GRF)", |b| {
        b.iter(|| rk4_step(&m, black_box(&x), &u, 1e-3, Contact::FromInput, &mut next))
    });
    c.bench_function("hrom/semi_implicit_step (ground model)", |b| {
        b.iter(|| semi_implicit_step(&m, black_box(&x), &u, 1e-4, &mut next))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
