//! Exact joint torques: with the torso welded in the air, the analytic static gravity torques of the
//! leg links hold every joint still, and the commanded torque is what the plant applied.
#![allow(clippy::needless_range_loop)] // legs are indexed in parallel arrays
use nalgebra::Vector3;
use onboard::{LegController, LegControllerConfig};
use sim::{Plant, PlantConfig, PlantInput};

fn hanging(scale: f64) -> f64 {
    let mut cfg = PlantConfig { fixed_base: true, ..Default::default() };
    cfg.initial.drop = 0.3;
    let mut plant = Plant::new(cfg).unwrap();
    let p = *plant.measurement();
    // A posture where every joint carries load: legs swung forward/sideways and bent.
    let legs = [
        Vector3::new(0.5, 0.3, 0.22),
        Vector3::new(-0.3, -0.2, 0.3),
        Vector3::new(0.8, 0.1, 0.18),
        Vector3::new(-0.6, -0.4, 0.26),
    ];
    let q: [Vector3<f64>; 4] =
        core::array::from_fn(|i| plant.geometry().hrom_to_joints(&legs[i], &Vector3::zeros()).unwrap().0);
    plant.set_posture(&p.rotation, &p.position, &q).unwrap();
    let ctrl = LegController::new(LegControllerConfig::default(), plant.params(), plant.config().foot_radius)
        .unwrap();
    let g_b = plant.measurement().rotation.transpose() * plant.gravity_s();
    let mut u = PlantInput::default();
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let m = *plant.measurement();
        for leg in 0..4 {
            u.torque[leg] = ctrl.gravity_torque(&m.q[leg], &g_b) * scale;
        }
        plant.step(&u).unwrap();
        assert_eq!(plant.applied().torque, u.torque, "commanded torque below the limit is applied unchanged");
        for leg in 0..4 {
            worst = worst.max((plant.measurement().q[leg] - q[leg]).amax());
        }
    }
    worst
}

#[test]
fn gravity_torques_hold_hanging_legs() {
    let exact = hanging(1.0);
    let off = hanging(1.02);
    let tiny = hanging(1.0 + 1e-6);
    println!(
        "max joint drift over 1 s: exact torques {exact:.3e} rad, torques +1e-6 {tiny:.3e} rad, torques +2 % {off:.3e} rad"
    );
    // The plant responds to a 1e-6 relative torque error (it is not asleep or clamped), with a
    // drift that scales with the error.
    assert!(tiny > 1e-7 && tiny < 1e-3, "drift under a 1e-6 torque error: {tiny}");
    assert!(exact < 1e-6, "joints drift {exact} rad under exact gravity torques");
    assert!(off > 100.0 * exact.max(1e-9), "a 2 % torque error must be visible");
}

#[test]
fn torque_and_thrust_are_clamped() {
    let mut plant = Plant::new(PlantConfig::default()).unwrap();
    let mut u = PlantInput::default();
    u.torque[1] = Vector3::new(25.0, -30.0, 3.0);
    u.thrust = Vector3::new(0.0, 300.0, 400.0);
    plant.step(&u).unwrap();
    let a = plant.applied();
    assert_eq!(a.torque[1], Vector3::new(10.0, -10.0, 3.0));
    assert!((a.thrust.norm() - 78.48).abs() < 1e-12);
    assert!((a.thrust.normalize() - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-12);
}

#[test]
fn joint_limits_stop_the_joints() {
    let mut cfg = PlantConfig { fixed_base: true, ..Default::default() };
    cfg.initial.drop = 0.3;
    let ranges = cfg.joint_ranges;
    let mut plant = Plant::new(cfg).unwrap();
    let mut u = PlantInput::default();
    // Drive every knee open and every frontal joint towards their upper limits.
    for leg in 0..4 {
        u.torque[leg] = Vector3::new(2.0, 0.0, 2.0);
    }
    for _ in 0..1500 {
        plant.step(&u).unwrap();
    }
    for leg in 0..4 {
        let q = plant.measurement().q[leg];
        println!(
            "leg {leg}: frontal {:.4} (max {}), knee {:.4} (max {})",
            q.x, ranges.frontal[1], q.z, ranges.knee[1]
        );
        assert!((q.x - ranges.frontal[1]).abs() < 0.01, "frontal joint not at its limit: {}", q.x);
        assert!((q.z - ranges.knee[1]).abs() < 0.01, "knee not at its limit: {}", q.z);
    }
}
