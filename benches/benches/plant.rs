//! The Rapier plant: one physics step (1 ms) of the 18-DOF Husky standing on a 45° slope under the
//! low-level leg controller, and the controller alone. Target: a step ≤ 50 µs (≥ 20× real time).
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use onboard::{LegController, LegControllerConfig, LegOutput, PlanReference};
use sim::{Plant, PlantConfig, PlantInput};
use std::hint::black_box;

fn standing(slope_deg: f64, solver_iterations: usize) -> (Plant, LegController) {
    let cfg = PlantConfig { slope_deg, solver_iterations, ..Default::default() };
    let plant = Plant::new(cfg).expect("valid plant config");
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .expect("valid gains");
    (plant, ctrl)
}

/// Reference that holds the standing posture; thrust cancels the along-slope weight so that the
/// 45° stance stays inside the friction cone.
fn reference(plant: &Plant) -> PlanReference {
    let thrust = Vector3::new(-plant.gravity_s().x * plant.total_mass(), 0.0, 0.0);
    sim::standing_reference(plant, &Vector3::new(0.0, 0.0, 0.30), &thrust)
}

fn bench(c: &mut Criterion) {
    for (name, slope, iters) in [
        ("plant/step (flat, 1 solver iteration)", 0.0, 1),
        ("plant/step (45°, 1 solver iteration)", 45.0, 1),
        ("plant/step (45°, 4 solver iterations)", 45.0, 4),
    ] {
        let (mut plant, ctrl) = standing(slope, iters);
        let r = reference(&plant);
        let mut u = PlantInput::default();
        c.bench_function(name, |b| {
            b.iter(|| {
                sim::control_on_truth(&ctrl, plant.measurement(), &plant.gravity_s(), &r, &mut u)
                    .expect("finite reference");
                plant.step(black_box(&u)).expect("finite input")
            })
        });
    }
    let (plant, ctrl) = standing(45.0, 1);
    let r = reference(&plant);
    let mut out = LegOutput::default();
    let state = plant.measurement().leg_state();
    c.bench_function("leg_control/compute (4 legs)", |b| {
        b.iter(|| ctrl.compute(black_box(&state), &plant.gravity_s(), black_box(&r), &mut out))
    });
    let mut x = hrom::State::zeros();
    c.bench_function("plant/hrom_state (projection)", |b| b.iter(|| plant.hrom_state(black_box(&mut x))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
