//! Determinism: two identical runs (noise on, same seed) give bit-identical trajectories.
#![allow(clippy::needless_range_loop)] // legs are indexed in parallel arrays
use nalgebra::Vector3;
use onboard::static_grf;
use onboard::{LegController, LegControllerConfig, PlanReference};
use sim::{Plant, PlantConfig, PlantInput, SensorConfig, SensorModel};

fn run(seed: u64) -> Vec<u64> {
    let mut cfg = PlantConfig { slope_deg: 20.0, ..Default::default() };
    cfg.noise.seed = seed;
    cfg.noise.joint_angle = 1e-3;
    cfg.noise.force = 0.1;
    let mut plant = Plant::new(cfg).unwrap();
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let q_ref = Vector3::new(0.0, 0.0, 0.30);
    let mass = plant.total_mass();
    // the reference computed at step k acts at step k + 1 (a one-step delay)
    let mut delayed = PlanReference::default();
    let mut u = PlantInput::default();
    let mut bits = Vec::new();
    for k in 0..1500 {
        let m = plant.sense();
        let feet = m.feet.map(|f| f.contact_point);
        let grf = static_grf(mass, &m.position, &feet, [true; 4], &plant.gravity_s(), &Vector3::zeros());
        let mut r = PlanReference::stand(&q_ref, &grf);
        r.thrust = Vector3::new(3.0 * (k as f64 * 0.01).sin(), 0.0, 2.0);
        let r = std::mem::replace(&mut delayed, r);
        if k == 0 {
            continue;
        }
        sim::control_on_truth(&ctrl, &m, &plant.gravity_s(), &r, &mut u).unwrap();
        plant.step(&u).unwrap();
        let t = plant.measurement();
        bits.extend(t.position.iter().chain(t.velocity.iter()).chain(t.rotation.iter()).map(|v| v.to_bits()));
        for leg in 0..4 {
            bits.extend(
                t.q[leg].iter().chain(t.qd[leg].iter()).chain(t.feet[leg].force.iter()).map(|v| v.to_bits()),
            );
        }
    }
    bits
}

/// The sensor model's frames of a run of the plant at rest (seeded noise, biases, walk).
fn frames(seed: u64) -> Vec<u64> {
    let plant = Plant::new(PlantConfig { slope_deg: 30.0, ..Default::default() }).unwrap();
    let mut s =
        SensorModel::new(SensorConfig { orientation: true, joint_rates: true, ..Default::default() }, seed)
            .unwrap();
    let m = *plant.measurement();
    (0..500)
        .flat_map(|k| {
            let f = s.sample(&plant, &m, k as f64 * 1e-3, 1e-3);
            let q = f.imu.quat.unwrap();
            let mut v: Vec<u64> = f
                .imu
                .gyro
                .iter()
                .chain(f.imu.accel.iter())
                .chain(q.coords.iter())
                .map(|x| x.to_bits())
                .collect();
            v.extend(f.q.iter().chain(f.qd.unwrap().iter()).map(|x| x.to_bits()));
            v
        })
        .collect()
}

#[test]
fn sensor_frames_are_seeded() {
    assert_eq!(frames(4), frames(4));
    assert_ne!(frames(4), frames(5));
}

#[test]
fn identical_runs_are_bit_identical() {
    let a = run(3);
    let b = run(3);
    assert_eq!(a.len(), b.len());
    let first = a.iter().zip(&b).position(|(x, y)| x != y);
    assert!(first.is_none(), "runs differ at entry {first:?}");
    // and the noise is in the loop: another seed, another run
    assert_ne!(a, run(4), "a different noise seed gave the same run");
}
