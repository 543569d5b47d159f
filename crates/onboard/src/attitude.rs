//! Attitude of the torso with respect to gravity (roll, pitch) and an integrated yaw, from the
//! gyro and the accelerometer — aided by leg odometry.
//!
//! **Why not a plain complementary / Mahony filter.** Those take the accelerometer's specific
//! force as the direction of gravity, which holds only when the body does not accelerate. A
//! trotting Husky accelerates at 3.3 m/s² RMS (measured in the plant at 45°); low-passing that to
//! the 0.5° target needs a time constant of ≈ 2 s (0.47° at 1 s, 0.16° at 3 s), and then a gyro
//! bias of 0.005 rad/s alone costs 0.6°. Instead the tilt is corrected by what leg odometry says
//! about the body's acceleration — a velocity-aided attitude observer, as velocity-aided AHRS do
//! with GPS. The filter keeps its own velocity `v̂` (O frame), propagated with the accelerometer
//! rotated by the attitude and pulled towards the leg-odometry velocity `R̂ v_b` (`v_b` the body
//! velocity the trusted stance feet imply, body frame) with gain `k_v`:
//! `v̂̇ = R̂ f_b + g + k_v (R̂ v_b − v̂)`. A tilt error `ε` (world frame, `R̂ = exp([ε]×) R`) makes
//! the propagated acceleration wrong by `ε × f_O` (`f_O = R̂ f_b`); in steady state the pull
//! cancels exactly that, `k_v e = −ε × f_O`, so
//!
//! `ε̂ = −(f_O × k_v e) / ‖f_O‖² ≈ (g × k_v e) / ‖g‖²` — with gravity for the mean specific
//! force (the instantaneous one swings with the gait, and so do the odometry's touchdown errors:
//! their correlation would bias the tilt) —
//! `R̂ ← exp(−k_tilt Δt [ε̂]×) R̂`,  `b̂_g ← b̂_g + k_bias Δt R̂ᵀ ε̂`.
//!
//! (Not the body Kalman filter's own velocity correction: that one also absorbs the jump of the
//! feet's relative positions `R̂ l_i` when `R̂` turns — a lever-arm effect a hundred times larger
//! and of the opposite sign, which turned this loop unstable when tried.)
//!
//! Yaw is not observable (ε̂ ⊥ f_O): it is integrated from the gyro. The gyro bias of the two
//! tilt axes is estimated by the integral term; the yaw-axis bias only from the start-up
//! calibration at rest ([`AttitudeFilter::init_at_rest`]). An accelerometer bias is not
//! separable from a tilt while the robot does not rotate: a bias `b` becomes a tilt of
//! `b / g` (0.29° for 0.05 m/s², 1.2° for 0.2 m/s²).
//!
//! With the optional orientation output of the IMU (attitude w.r.t. gravity, arbitrary yaw), its
//! tilt pulls the estimate with gain `k_quat`: `ε̂_q = e_z × (R̂ R_qᵀ e_z)`.
use crate::error::{check_range, OnboardError};
use hrom::so3;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Gains of the attitude filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttitudeSettings {
    /// Tilt correction gain from the velocity aiding, `k_tilt` (1/s). Default 1.0.
    pub tilt_gain: f64,
    /// Pull of the filter's velocity towards the leg odometry, `k_v` (1/s). Default 10.
    pub velocity_gain: f64,
    /// Gyro-bias integral gain, `k_bias` (1/s²). Default 0.05.
    pub bias_gain: f64,
    /// Pull towards the IMU's orientation output, `k_quat` (1/s); used only when the frame
    /// carries one. Default 5.
    pub quat_gain: f64,
}

impl Default for AttitudeSettings {
    fn default() -> Self {
        Self { tilt_gain: 1.0, velocity_gain: 10.0, bias_gain: 0.05, quat_gain: 5.0 }
    }
}

impl AttitudeSettings {
    /// Checks the gains (finite, in [0, 1e3]).
    pub fn validate(&self) -> Result<(), OnboardError> {
        check_range("estimation.attitude.tilt_gain", self.tilt_gain, 0.0, 1e3)?;
        check_range("estimation.attitude.velocity_gain", self.velocity_gain, 0.0, 1e3)?;
        check_range("estimation.attitude.bias_gain", self.bias_gain, 0.0, 1e3)?;
        check_range("estimation.attitude.quat_gain", self.quat_gain, 0.0, 1e3)
    }
}

/// The attitude estimate `R̂` (body → O) and the gyro bias `b̂_g`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeFilter {
    settings: AttitudeSettings,
    r: Matrix3<f64>,
    bias: Vector3<f64>,
    v: Vector3<f64>,
    steps: u32,
}

/// The rotation with the smallest angle that takes the unit vector `a` onto `b` (both unit).
/// Antiparallel vectors turn about x (any perpendicular axis would do).
pub fn shortest_arc(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let c = a.dot(b).clamp(-1.0, 1.0);
    let axis = a.cross(b);
    let s = axis.norm();
    if s < 1e-12 {
        return if c > 0.0 {
            Matrix3::identity()
        } else {
            so3::exp(&Vector3::new(core::f64::consts::PI, 0.0, 0.0))
        };
    }
    so3::exp(&(axis * (libm::atan2(s, c) / s)))
}

impl AttitudeFilter {
    /// A filter at identity attitude and zero bias; call [`Self::init_at_rest`] before use.
    pub fn new(settings: AttitudeSettings) -> Self {
        Self { settings, r: Matrix3::identity(), bias: Vector3::zeros(), v: Vector3::zeros(), steps: 0 }
    }

    /// Initialises from the mean specific force `f_b` and mean gyro rate of a period at rest:
    /// roll and pitch level the measured gravity (the smallest rotation taking the body's "up",
    /// `f_b / ‖f_b‖`, onto z of O — this fixes O's yaw for any attitude short of upside down:
    /// standing on a 45° slope facing up it, O's x is the horizontal heading), the gyro bias is
    /// the mean rate.
    pub fn init_at_rest(&mut self, f_b: &Vector3<f64>, gyro_mean: &Vector3<f64>) {
        let n = f_b.norm();
        let up = if n > 1e-6 { f_b / n } else { Vector3::z() };
        self.r = shortest_arc(&up, &Vector3::z());
        self.bias = *gyro_mean;
        self.v = Vector3::zeros();
        self.steps = 0;
    }

    /// Attitude `R̂` (body → O).
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.r
    }

    /// Gyro bias estimate, body frame (rad/s).
    pub fn bias(&self) -> &Vector3<f64> {
        &self.bias
    }

    /// Body rate corrected for the bias (rad/s).
    pub fn omega(&self, gyro: &Vector3<f64>) -> Vector3<f64> {
        gyro - self.bias
    }

    /// Propagates by one step with the gyro: `R̂ ← R̂ exp([(ω_m − b̂) Δt]×)`.
    pub fn predict(&mut self, gyro: &Vector3<f64>, dt: f64) {
        self.r *= so3::exp(&(self.omega(gyro) * dt));
        self.steps += 1;
        if self.steps % 256 == 0 {
            self.r = so3::orthonormalize(&self.r);
        }
    }

    /// The velocity-aided tilt correction of one step (module docs): the filter's velocity is
    /// propagated with the specific force `f_b` (body frame) and gravity `g_o` (O frame), and — if
    /// any stance foot is trusted — pulled towards the leg-odometry body velocity `v_b` (body
    /// frame), the pull turned into a tilt correction.
    pub fn aid(&mut self, f_b: &Vector3<f64>, g_o: &Vector3<f64>, v_b: Option<&Vector3<f64>>, dt: f64) {
        let f_o = self.r * f_b;
        self.v += (f_o + g_o) * dt;
        let Some(v_b) = v_b else { return };
        let pull = (self.r * v_b - self.v) * self.settings.velocity_gain;
        self.v += pull * dt;
        // the mean specific force is −g: gravity's direction, not the instantaneous f_O (whose
        // gait-phase swings correlate with the odometry's touchdown errors and would bias ε̂)
        let g = g_o.norm();
        if g < 1.0 {
            return; // no gravity: no tilt reference
        }
        let eps = g_o.cross(&pull) / (g * g);
        self.apply(&eps, self.settings.tilt_gain, dt);
    }

    /// Tilt correction towards the IMU's orientation output `q` (body → gravity frame, any yaw).
    pub fn correct_orientation(&mut self, q: &Quaternion<f64>, dt: f64) {
        let rq = UnitQuaternion::from_quaternion(*q).to_rotation_matrix().into_inner();
        let up_b = rq.transpose() * Vector3::z();
        let eps = Vector3::z().cross(&(self.r * up_b));
        self.apply(&eps, self.settings.quat_gain, dt);
    }

    fn apply(&mut self, eps: &Vector3<f64>, gain: f64, dt: f64) {
        self.r = so3::exp(&(eps * (-gain * dt))) * self.r;
        self.bias += self.r.transpose() * eps * (self.settings.bias_gain * dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shortest_arc_maps_a_onto_b() {
        let a = Vector3::new(0.3, -0.4, 0.8).normalize();
        let b = Vector3::z();
        assert!((shortest_arc(&a, &b) * a - b).norm() < 1e-12);
        assert!((shortest_arc(&b, &b) - Matrix3::identity()).norm() < 1e-15);
        assert!((shortest_arc(&-b, &b) * -b - b).norm() < 1e-12);
    }

    /// On a tilted plane at rest the specific force fixes roll and pitch exactly; a tilt error
    /// decays under the velocity aiding, with the time constant 1/k_tilt.
    #[test]
    fn levels_at_rest_and_corrects_a_tilt_error() {
        let th: f64 = 0.6;
        let r_true = so3::exp(&Vector3::new(0.1, th, 0.0));
        let f_b = r_true.transpose() * Vector3::new(0.0, 0.0, 9.81);
        let mut a = AttitudeFilter::new(AttitudeSettings::default());
        a.init_at_rest(&f_b, &Vector3::zeros());
        let up_err = (a.rotation() * f_b).normalize() - Vector3::z();
        assert!(up_err.norm() < 1e-12);
        // perturb the tilt by 0.02 rad about x; the robot stands still (leg odometry: v_b = 0)
        let eps0 = Vector3::new(0.02, 0.0, 0.0);
        a.r = so3::exp(&eps0) * a.r;
        let dt = 1e-3;
        let g_o = Vector3::new(0.0, 0.0, -9.81);
        for _ in 0..5000 {
            a.aid(&f_b, &g_o, Some(&Vector3::zeros()), dt);
        }
        let r_true_o = shortest_arc(&f_b.normalize(), &Vector3::z());
        let left = so3::log(&(a.r * r_true_o.transpose())).norm();
        // a second-order loop (velocity pull 10/s, tilt 1/s): after 5 s ≈ e^{−5}·(1 + …) of the
        // 0.02 rad; the gyro-bias integral picked up part of the kick, which is why not exactly
        assert!(left < 0.02 * 0.02, "left {left}");
    }
}
