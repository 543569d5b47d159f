//! Swing tracking of a planned foot path with the torso held, and thrust acting on the whole robot.
#![allow(clippy::needless_range_loop)] // legs are indexed in parallel arrays
use nalgebra::Vector3;
use onboard::{LegCommand, LegController, LegControllerConfig, LegMode, PlanReference};
use sim::{Plant, PlantConfig, PlantInput};

#[test]
fn swing_leg_tracks_the_planned_foot_path() {
    let mut cfg = PlantConfig { fixed_base: true, ..Default::default() };
    cfg.initial.drop = 0.3;
    let mut plant = Plant::new(cfg).unwrap();
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let w = 2.0 * core::f64::consts::PI * 2.0; // 2 Hz, a trot step
    let (a_phi, a_gam, a_r) = (0.3, 0.1, 0.04);
    let mut u = PlantInput::default();
    let mut worst: f64 = 0.0;
    let mut r = PlanReference::default();
    for k in 0..1000 {
        let t = (k + 1) as f64 * plant.dt();
        for leg in 0..4 {
            let ph = leg as f64;
            r.legs[leg] = LegCommand {
                mode: LegMode::Swing,
                q_ref: Vector3::new(
                    a_phi * (w * t + ph).sin(),
                    a_gam * (w * t + ph).sin(),
                    0.28 + a_r * (w * t + ph).cos(),
                ),
                qd_ref: Vector3::new(
                    a_phi * w * (w * t + ph).cos(),
                    a_gam * w * (w * t + ph).cos(),
                    -a_r * w * (w * t + ph).sin(),
                ),
                grf_ref: Vector3::zeros(),
            };
        }
        sim::control_on_truth(&ctrl, plant.measurement(), &plant.gravity_s(), &r, &mut u).unwrap();
        plant.step(&u).unwrap();
        if k >= 200 {
            let m = plant.measurement();
            for leg in 0..4 {
                let d = plant.geometry().foot_from_hip(&m.q[leg]);
                let d_ref = hrom::kinematics::foot_from_hip(&r.legs[leg].q_ref);
                worst = worst.max((d - d_ref).norm());
            }
        }
    }
    println!("swing tracking at 2 Hz (±{a_phi} rad, ±{a_gam} rad, ±{a_r} m): max foot error {:.2} mm, peak applied torque {:.2} N·m", worst * 1e3, plant.applied().torque.iter().map(|t| t.amax()).fold(0.0, f64::max));
    assert!(worst < 0.01, "swing foot error {worst} m");
}

#[test]
fn thrust_accelerates_the_whole_robot() {
    let mut cfg = PlantConfig { gravity: 0.0, ..Default::default() };
    cfg.initial.drop = 0.5;
    let mut plant = Plant::new(cfg).unwrap();
    let c0 = plant.com();
    let thrust = Vector3::new(3.0, -1.0, 2.0);
    let u = PlantInput { thrust, ..Default::default() };
    let n = 200;
    for _ in 0..n {
        plant.step(&u).unwrap();
    }
    let t = n as f64 * plant.dt();
    let expected = thrust / plant.total_mass() * (0.5 * t * t);
    let got = plant.com() - c0;
    // Semi-implicit Euler: x_n = a dt² n(n+1)/2, i.e. ½ a t² (1 + 1/n).
    let expected_discrete = expected * (1.0 + 1.0 / n as f64);
    println!(
        "COM displacement under thrust: {:?} m, expected {:?} m",
        got.as_slice(),
        expected_discrete.as_slice()
    );
    assert!((got - expected_discrete).norm() < 1e-3 * expected.norm());
}
