//! One MPC tick (warm start + linearisation + Clarabel QP) of the default MPC horizon on 45°,
//! ticking along a closed sequence (each tick starts where the previous plan predicts).
use colloc::{Mpc, MpcSettings, PlanSample};
use criterion::{criterion_group, criterion_main, Criterion};
use hrom::layout::standing_state;
use hrom::{Model, Params};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let p = Params::husky();
    let model = Model::new(p, 45f64.to_radians()).unwrap();
    let settings = MpcSettings::default();
    let dt = settings.problem.h();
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
    let mut g = c.benchmark_group("colloc");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("mpc_tick (default horizon)", |b| {
        b.iter(|| {
            let plan = mpc.tick(black_box(t), black_box(&x)).unwrap();
            plan.sample(t + dt, &mut s);
            x = s.x;
            t += dt;
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
