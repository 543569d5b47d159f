//! What crosses the firmware boundary every millisecond: the sensor frame in, the actuator
//! command out (DESIGN §8). Joint order everywhere: legs FR, FL, HR, HL, each (frontal hip,
//! sagittal hip, knee); index `3 · leg + joint`.
use crate::error::{check_finite, check_range, OnboardError};
use hrom::N_LEGS;
use nalgebra::{Quaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Number of actuated joints (3 per leg).
pub const N_JOINTS: usize = 12;

/// Joint vectors per leg `(frontal, sagittal, knee)` (rad, rad/s or N·m), legs 0 FR, 1 FL, 2 HR, 3 HL.
pub type LegJoints = [Vector3<f64>; N_LEGS];

/// Flat joint array (12) → per-leg triples.
pub fn legs_from_flat(v: &[f64; N_JOINTS]) -> LegJoints {
    core::array::from_fn(|leg| Vector3::new(v[3 * leg], v[3 * leg + 1], v[3 * leg + 2]))
}

/// Per-leg triples → flat joint array (12).
pub fn flat_from_legs(v: &LegJoints) -> [f64; N_JOINTS] {
    core::array::from_fn(|i| v[i / 3][i % 3])
}

/// One sample of the torso IMU (axes of the body frame b: x forward, y left, z up; the IMU is at
/// the torso COM).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Body angular rate, body frame (rad/s).
    pub gyro: Vector3<f64>,
    /// Specific force `Rᵀ (a − g)`, body frame (m/s²): `(0, 0, +9.81)` when standing level.
    pub accel: Vector3<f64>,
    /// Optional attitude output `(w, x, y, z)`: body → a gravity-aligned frame with z up and an
    /// arbitrary (unknown) yaw. Only its roll and pitch are used.
    pub quat: Option<Quaternion<f64>>,
}

/// Everything the controller learns of the robot in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFrame {
    /// Sensor time (s); consecutive frames one physics step apart.
    pub t: f64,
    /// Torso IMU.
    pub imu: ImuSample,
    /// Joint encoder angles, flat (rad).
    pub q: [f64; N_JOINTS],
    /// Joint rates if the drives report them (rad/s); else the onboard filter differentiates `q`.
    pub qd: Option<[f64; N_JOINTS]>,
}

impl Default for SensorFrame {
    fn default() -> Self {
        Self {
            t: 0.0,
            imu: ImuSample { gyro: Vector3::zeros(), accel: Vector3::new(0.0, 0.0, 9.81), quat: None },
            q: [0.0; N_JOINTS],
            qd: None,
        }
    }
}

/// Ranges a frame must respect (the sensors' data-sheet ranges), see [`SensorFrame::check`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrameLimits {
    /// Gyro range, per axis (rad/s). Default 34.9 (±2000 °/s).
    pub gyro_range: f64,
    /// Accelerometer range, per axis (m/s²). Default 235 (±24 g).
    pub accel_range: f64,
    /// Largest |joint angle| accepted (rad). Default π.
    pub joint_range: f64,
    /// Largest |joint rate| accepted (rad/s). Default 200.
    pub joint_rate_range: f64,
}

impl Default for FrameLimits {
    fn default() -> Self {
        Self {
            gyro_range: 34.9,
            accel_range: 235.0,
            joint_range: core::f64::consts::PI,
            joint_rate_range: 200.0,
        }
    }
}

const Q_FIELDS: [&str; N_JOINTS] = [
    "joints.q[0]",
    "joints.q[1]",
    "joints.q[2]",
    "joints.q[3]",
    "joints.q[4]",
    "joints.q[5]",
    "joints.q[6]",
    "joints.q[7]",
    "joints.q[8]",
    "joints.q[9]",
    "joints.q[10]",
    "joints.q[11]",
];

impl SensorFrame {
    /// Checks every entry: finite, inside `lim` (a saturated reading sits on the range and
    /// passes; beyond it is a fault), the orientation output a unit quaternion (±1e-3).
    pub fn check(&self, lim: &FrameLimits) -> Result<(), OnboardError> {
        check_finite("t", &[self.t])?;
        check_finite("imu.gyro", self.imu.gyro.as_slice())?;
        check_finite("imu.accel", self.imu.accel.as_slice())?;
        let g = lim.gyro_range * (1.0 + 1e-9);
        for &w in self.imu.gyro.iter() {
            check_range("imu.gyro", w, -g, g)?;
        }
        let a = lim.accel_range * (1.0 + 1e-9);
        for &f in self.imu.accel.iter() {
            check_range("imu.accel", f, -a, a)?;
        }
        if let Some(q) = self.imu.quat {
            check_finite("imu.quat", q.coords.as_slice())?;
            check_range("imu.quat (norm)", q.norm(), 1.0 - 1e-3, 1.0 + 1e-3)?;
        }
        for (i, &q) in self.q.iter().enumerate() {
            check_range(Q_FIELDS[i], q, -lim.joint_range, lim.joint_range)?;
        }
        if let Some(qd) = &self.qd {
            check_finite("joints.qd", qd)?;
            for &v in qd {
                check_range("joints.qd", v, -lim.joint_rate_range, lim.joint_rate_range)?;
            }
        }
        Ok(())
    }
}

/// What the controller commands for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorCommand {
    /// Joint torques, flat (N·m), clamped to ±`torque_max`.
    pub tau: [f64; N_JOINTS],
    /// Total thrust of the propulsion unit on the torso, body frame (N), ‖·‖ ≤ `thrust_max`.
    pub thrust_body: Vector3<f64>,
}

impl Default for ActuatorCommand {
    fn default() -> Self {
        Self { tau: [0.0; N_JOINTS], thrust_body: Vector3::zeros() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_frames_name_the_field() {
        let lim = FrameLimits::default();
        let ok = SensorFrame::default();
        ok.check(&lim).unwrap();
        let mut f = ok;
        f.imu.gyro.y = f64::NAN;
        assert_eq!(f.check(&lim), Err(OnboardError::NonFinite { field: "imu.gyro" }));
        let mut f = ok;
        f.imu.accel.z = 300.0;
        assert!(matches!(f.check(&lim), Err(OnboardError::OutOfRange { field: "imu.accel", .. })));
        let mut f = ok;
        f.imu.accel.z = 235.0; // saturated, not a fault
        f.check(&lim).unwrap();
        let mut f = ok;
        f.q[7] = f64::INFINITY;
        assert_eq!(f.check(&lim), Err(OnboardError::NonFinite { field: "joints.q[7]" }));
        let mut f = ok;
        f.imu.quat = Some(Quaternion::new(2.0, 0.0, 0.0, 0.0));
        assert!(matches!(f.check(&lim), Err(OnboardError::OutOfRange { field: "imu.quat (norm)", .. })));
        let mut f = ok;
        f.qd = Some([0.0; N_JOINTS]);
        f.qd.as_mut().unwrap()[3] = f64::NAN;
        assert_eq!(f.check(&lim), Err(OnboardError::NonFinite { field: "joints.qd" }));
    }

    #[test]
    fn flat_and_legs_round_trip() {
        let v: [f64; N_JOINTS] = core::array::from_fn(|i| i as f64);
        let legs = legs_from_flat(&v);
        assert_eq!(legs[2], Vector3::new(6.0, 7.0, 8.0));
        assert_eq!(flat_from_legs(&legs), v);
    }
}
