//! Probe: the estimator on a robot standing still, perfect sensors, with a tilt-error kick.
use nalgebra::Vector3;
use onboard::{ActivePlan, Estimator, EstimatorSettings, SensorFrame};
fn main() {
    let p = hrom::Params::husky();
    let mut est = Estimator::new(EstimatorSettings::default(), &p, 0.015).unwrap();
    let leg = hrom::kinematics::KneeLeg::from_params(&p);
    let (q, _) = leg.hrom_to_joints(&Vector3::new(0.0, 0.0, 0.3), &Vector3::zeros()).unwrap();
    let th: f64 = std::env::var("TH").map(|s| s.parse().unwrap()).unwrap_or(0.0);
    // body aligned with a slope of th: up in body = (sin th, 0, cos th)
    let f_b = Vector3::new(th.sin(), 0.0, th.cos()) * 9.81;
    let mut frame = SensorFrame::default();
    for l in 0..4 {
        for j in 0..3 {
            frame.q[3 * l + j] = q[j];
        }
    }
    frame.imu.accel = f_b;
    let none = ActivePlan::default();
    let sched = onboard::ContactSchedule::STAND;
    let _ = none;
    for k in 0..6000 {
        frame.t = k as f64 * 1e-3;
        // a gyro kick at t = 1 s: 0.02 rad about x over 10 ms (not real motion: a sensor glitch)
        frame.imu.gyro =
            if (1000..1010).contains(&k) { Vector3::new(2.0, 0.0, 0.0) } else { Vector3::zeros() };
        let e = est.step(&frame, &sched).unwrap();
        if k % 250 == 0 || (1000..1030).contains(&k) && k % 5 == 0 {
            let up = e.rotation_o.transpose() * Vector3::z();
            let up_true = f_b.normalize();
            println!(
                "t {:.3} att_err {:.5} rad  v {:.5} {:.5} {:.5} slope {:.3}",
                frame.t,
                up.dot(&up_true).clamp(-1.0, 1.0).acos(),
                e.velocity_o.x,
                e.velocity_o.y,
                e.velocity_o.z,
                e.slope.to_degrees()
            );
        }
    }
}
