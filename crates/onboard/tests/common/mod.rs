//! Sensor frames of analytic cases, written from the kinematics (no simulator).
#![allow(dead_code)]
use hrom::kinematics::KneeLeg;
use hrom::{so3, Params};
use nalgebra::{Matrix3, Vector3};
use onboard::{ImuSample, SensorFrame, N_JOINTS};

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
