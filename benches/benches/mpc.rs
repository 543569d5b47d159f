//! One MPC tick (warm start + linearisation + Clarabel QP) of the default MPC horizon on 45°,
//! ticking along a closed sequence (each tick starts where the previous plan predicts): once on
//! the knot grid (tick every h) and once at the closed loop's 50 Hz (off-grid tick times, the
//! first interval shortened to the grid). Both transcriptions: the default torso-only one and
//! the full (legs-included) one of the paper.
//!
//! `MPC_QPTOL` overrides the warm-tick Clarabel tolerance (`scp.qp_tol`) for comparisons.
use colloc::{Formulation, Mpc, MpcSettings, PlanSample};
use criterion::{criterion_group, criterion_main, Criterion};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Duration;

fn ticking_mpc(dt: f64, formulation: Formulation) -> (Mpc, hrom::State, f64) {
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).unwrap();
    let mut settings = MpcSettings::default();
    settings.problem.formulation = formulation;
    if let Some(tol) = std::env::var("MPC_QPTOL").ok().and_then(|v| v.parse().ok()) {
        settings.scp.qp_tol = tol;
    }
    let mut mpc = Mpc::new(model, settings).unwrap();
    let mut x = standing_state(&Vector3::new(0.0, 0.0, p.nominal_leg_length), p.nominal_height());
    let mut s = PlanSample::default();
    let mut t = 0.0;
    // warm-up past the cold start
    for _ in 0..4 {
        mpc.tick(t, &x).unwrap();
        mpc.sample(t + dt, &mut s);
        x = s.x;
        t += dt;
    }
    (mpc, x, t)
}

fn bench(c: &mut Criterion) {
    let h = MpcSettings::default().problem.h();
    let mut g = c.benchmark_group("colloc");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    let cases = [
        ("mpc_tick (default horizon)", h, Formulation::torso()),
        ("mpc_tick 50 Hz (default horizon)", 0.02, Formulation::torso()),
        ("mpc_tick full (default horizon)", h, Formulation::Full),
        ("mpc_tick full 50 Hz (default horizon)", 0.02, Formulation::Full),
    ];
    for (name, dt, formulation) in cases {
        let (mut mpc, mut x, mut t) = ticking_mpc(dt, formulation);
        let mut s = PlanSample::default();
        g.bench_function(name, |b| {
            b.iter(|| {
                let plan = mpc.tick(black_box(t), black_box(&x)).unwrap();
                plan.sample(t + dt, &mut s);
                x = s.x;
                t += dt;
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
