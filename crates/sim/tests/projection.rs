//! Projection consistency: the HROM feet of the projected state equal the plant's feet (Rapier link
//! poses), and joint → HROM → joint is the identity.
#![allow(clippy::needless_range_loop)] // legs are indexed in parallel arrays
use nalgebra::{Rotation3, Vector3};
use sim::{Plant, PlantConfig, PlantInput};

#[test]
fn hrom_feet_of_the_projected_state_match_the_plant() {
    let mut cfg = PlantConfig { gravity: 0.0, ..Default::default() };
    cfg.initial.drop = 0.5;
    let mut plant = Plant::new(cfg).unwrap();
    let legs = [
        Vector3::new(0.3, 0.2, 0.25),
        Vector3::new(-0.5, -0.3, 0.33),
        Vector3::new(0.6, 0.3, 0.2),
        Vector3::new(-0.2, 0.1, 0.29),
    ];
    let q: [Vector3<f64>; 4] =
        core::array::from_fn(|i| plant.geometry().hrom_to_joints(&legs[i], &Vector3::zeros()).unwrap().0);
    let rot = Rotation3::from_euler_angles(0.2, -0.1, 0.3).into_inner();
    plant.set_posture(&rot, &Vector3::new(0.1, 0.2, 0.8), &q).unwrap();
    let params = *plant.params();
    let geom = *plant.geometry();
    let mut x = hrom::State::zeros();
    let mut u = PlantInput::default();
    let (mut worst_p, mut worst_v, mut worst_rt): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut prev = plant.measurement().feet.map(|f| f.position);
    let mut worst_fd: f64 = 0.0;
    for k in 0..400 {
        let t = k as f64 * plant.dt();
        for leg in 0..4 {
            let ph = leg as f64;
            u.torque[leg] =
                Vector3::new((7.0 * t + ph).sin(), (5.0 * t + 2.0 * ph).cos(), 0.5 * (9.0 * t - ph).sin())
                    * 0.01;
        }
        u.thrust = Vector3::new(0.5, -0.3, 1.0);
        plant.step(&u).unwrap();
        plant.hrom_state(&mut x).unwrap();
        let m = plant.measurement();
        for leg in 0..4 {
            let p_h = hrom::kinematics::foot_position(&params, &x, leg);
            let v_h = hrom::kinematics::foot_velocity(&params, &x, leg);
            worst_p = worst_p.max((p_h - m.feet[leg].position).amax());
            worst_v = worst_v.max((v_h - m.feet[leg].velocity).amax());
            // Independent check of the velocity: the Rapier foot positions' backward difference
            // (the step integrates positions with the end-of-step velocity; gentle torques keep the
            // joints off their limits, whose position correction would break that).
            let fd = (m.feet[leg].position - prev[leg]) / plant.dt();
            worst_fd = worst_fd.max((fd - v_h).norm() / v_h.norm().max(1e-3));
            prev[leg] = m.feet[leg].position;
            let (qh, qhd) = geom.joints_to_hrom(&m.q[leg], &m.qd[leg]).unwrap();
            let (q2, qd2) = geom.hrom_to_joints(&qh, &qhd).unwrap();
            worst_rt = worst_rt.max((q2 - m.q[leg]).amax()).max((qd2 - m.qd[leg]).amax());
        }
    }
    println!("HROM vs plant feet: position {worst_p:.3e} m, velocity {worst_v:.3e} m/s (vs finite differences of Rapier poses: {:.2} % rel.); joint round trip {worst_rt:.3e}", worst_fd * 100.0);
    assert!(worst_p < 1e-6, "foot position mismatch {worst_p}");
    assert!(worst_v < 1e-6, "foot velocity mismatch {worst_v}");
    assert!(worst_fd < 0.02, "foot velocity vs finite differences {worst_fd}");
    assert!(worst_rt < 1e-9, "joint round trip {worst_rt}");
}
