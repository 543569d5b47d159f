//! The onboard controller: one firmware step (sensor frame → estimator → four legs' control →
//! actuator command) on a stream of real sensor frames of Husky standing on a 45° slope, with a
//! plan active. Target: ≤ 10 µs here (the flight controller has 1 ms).
use criterion::{criterion_group, criterion_main, Criterion};
use onboard::{ActivePlan, ContactSchedule, Knots, Onboard, OnboardSettings, SensorFrame};
use sim::{Plant, PlantConfig, SensorConfig, SensorModel};
use std::hint::black_box;

/// 2000 frames of the plant at rest on 45° (noise on), the robot released after 1000.
fn frames() -> (Vec<SensorFrame>, hrom::Params) {
    let plant = Plant::new(PlantConfig { slope_deg: 45.0, ..Default::default() }).expect("valid plant");
    let mut s = SensorModel::new(SensorConfig::default(), 1).expect("valid sensors");
    let m = *plant.measurement();
    let f = (0..4000)
        .map(|k| s.sample(&plant, &m, k as f64 * 1e-3 - 1.0, if k < 1000 { 0.0 } else { 1e-3 }))
        .collect();
    (f, *plant.params())
}

/// A standing plan of the trot's contact schedule over the estimate of the settled robot.
fn plan(x: &hrom::State, g: f64) -> ActivePlan {
    let n = 9;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.0625).collect();
    let xs = vec![*x; n];
    let mut u = hrom::Input::zeros();
    for leg in 0..4 {
        u[12 + 3 * leg + 2] = 6.32 * g / 4.0;
    }
    let us = vec![u; n];
    let stance = vec![[true; 4]; n - 1];
    let xdot = vec![hrom::State::zeros(); n];
    let trot = ContactSchedule { period: 0.5, duty: [0.5; 4], phase_offset: [0.0, 0.5, 0.5, 0.0] };
    let mut p = ActivePlan::default();
    p.load(&Knots { t: &t, x: &xs, xdot: &xdot, u: &us, stance: &stance }, trot, 0.78).expect("valid plan");
    p
}

/// One step per frame of the stream, replayed later in time when it runs out (the estimator
/// only takes advancing frames), under the name `name`.
fn bench_steps(c: &mut Criterion, name: &str, settings: OnboardSettings) {
    let (frames, params) = frames();
    let mut robot = Onboard::new(settings, &params).expect("valid settings");
    let none = ActivePlan::default();
    for f in &frames[..1000] {
        let _ = robot.step(f, &none);
    }
    let active = plan(&robot.estimate().x, params.gravity);
    let (mut k, mut lap) = (1000, 0.0);
    c.bench_function(name, |b| {
        b.iter(|| {
            if k == frames.len() {
                k = 1000;
                lap += 3.0;
            }
            let mut f = frames[k];
            f.t += lap;
            let out = robot.step(black_box(&f), &active);
            k += 1;
            out
        })
    });
    assert_eq!(robot.rejected_frames(), 0, "the bench stepped on rejected frames");
}

fn bench(c: &mut Criterion) {
    eprintln!("size_of::<Onboard>() = {} B", std::mem::size_of::<Onboard>());
    // the defaults: each foot's ground looked up in the foothold map, the touchdown seek
    let defaults = OnboardSettings::default();
    assert!(defaults.estimator.local_grounds, "the defaults have local grounds");
    bench_steps(c, "onboard/step (estimator + 4 legs, local grounds: the defaults)", defaults);
    // the single plane of earlier revisions, read from its config file
    let plane = wair::Scenario::from_toml(include_str!("../../configs/single-plane.toml"))
        .expect("configs/single-plane.toml is a valid scenario")
        .onboard_settings(PlantConfig::default().foot_radius);
    assert!(!plane.estimator.local_grounds, "the single plane has no local grounds");
    bench_steps(c, "onboard/step (single plane: configs/single-plane.toml)", plane);
}

criterion_group!(benches, bench);
criterion_main!(benches);
