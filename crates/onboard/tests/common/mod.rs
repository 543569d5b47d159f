//! Sensor frames of analytic cases, written from the kinematics (no simulator).
#![allow(dead_code)]
use hrom::kinematics::KneeLeg;
use hrom::{layout, so3, Input, Params, State};
use nalgebra::{Matrix3, Vector3};
use onboard::{ActivePlan, ContactSchedule, ImuSample, Knots, SensorFrame, N_JOINTS};

/// Encoder angles of every leg at HROM coordinates `q` (φ, γ, r).
pub fn joints(p: &Params, q: &Vector3<f64>) -> [f64; N_JOINTS] {
    let (qj, _) = KneeLeg::from_params(p).hrom_to_joints(q, &Vector3::zeros()).unwrap();
    core::array::from_fn(|i| qj[i % 3])
}

/// Body → world attitude of a robot standing level on a plane that rises at `slope` (rad) along
/// world x, turned about the plane normal by `yaw` (rad).
pub fn standing_attitude(slope: f64, yaw: f64) -> Matrix3<f64> {
    so3::rot_y(-slope) * so3::rot_z(yaw)
}

/// A perfect frame of the robot at rest with attitude `r_wb`, legs at `q`.
pub fn at_rest(p: &Params, r_wb: &Matrix3<f64>, q: &Vector3<f64>, t: f64) -> SensorFrame {
    SensorFrame {
        t,
        imu: ImuSample {
            gyro: Vector3::zeros(),
            accel: r_wb.transpose() * Vector3::new(0.0, 0.0, p.gravity),
            quat: None,
        },
        q: joints(p, q),
        qd: None,
    }
}

/// A plan at the posture `q` (every leg): leg 0 swings from 0.5 s and touches down (planned)
/// at 0.6 s; the other legs stand throughout.
pub fn one_swing_plan(q: &Vector3<f64>) -> ActivePlan {
    let mut x = State::zeros();
    for leg in 0..4 {
        layout::set_leg_q(&mut x, leg, q);
    }
    layout::set_rotation(&mut x, &Matrix3::identity());
    let xs = [x; 3];
    let us = [Input::zeros(); 3];
    let mut p = ActivePlan::default();
    let stance = [[false, true, true, true], [true; 4]];
    let knots = Knots { t: &[0.5, 0.6, 1.6], x: &xs, xdot: &[State::zeros(); 3], u: &us, stance: &stance };
    let schedule =
        ContactSchedule { period: 1.0, duty: [0.5, 1.0, 1.0, 1.0], phase_offset: [0.6, 0.0, 0.0, 0.0] };
    p.load(&knots, schedule, 0.0).unwrap();
    p
}
