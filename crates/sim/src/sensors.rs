//! The robot's sensors (DESIGN §8): what the simulated world hands the onboard controller — and
//! nothing else. A torso IMU (gyro, accelerometer, optional orientation output) and 12 joint
//! encoders, sampled once per physics step, seeded and deterministic.
//!
//! Defaults are a small robot's MEMS IMU and magnetic encoders (sources in the README): Bosch
//! BMI088-class gyro (noise density ≈ 0.014 °/s/√Hz, i.e. σ ≈ 0.005 rad/s per 1 kHz sample
//! after the sensor's own filtering; MIT's simulator uses 0.005 too) and accelerometer (≈ 175
//! µg/√Hz → σ 0.04 m/s²), turn-on biases up to 0.005 rad/s and 0.05 m/s², a gyro bias random walk
//! of 1e-4 rad/s/√s, ranges ±2000 °/s and ±24 g; 14-bit absolute joint encoders with 1 LSB of
//! noise before quantisation.
//!
//! Models: gyro `ω_m = sat(ω_b + b_g(t) + n)`, `ḃ_g` white; accelerometer at the torso COM
//! `f_m = sat(Rᵀ (a − g) + b_a + n)` with `a` the COM acceleration over the last step (the
//! velocity difference of the step, exactly what the physics integrated); orientation output
//! `q = R_z(ψ₀) R_Wb exp([n]×)` with a random yaw offset ψ₀ drawn at turn-on (its yaw means
//! nothing); encoders `q_m = Δ · round((q + n) / Δ)`, `Δ = 2π / 2^bits`.
use crate::error::{check_range, SimError};
use crate::noise::Gaussian;
use crate::plant::{Measurement, Plant};
use hrom::N_LEGS;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use onboard::{ImuSample, SensorFrame, N_JOINTS};
use serde::{Deserialize, Serialize};

/// Sensor settings (TOML `[sensors]`). Standard deviations are per sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Gyro white noise (rad/s). Default 0.005.
    pub gyro_noise: f64,
    /// Gyro turn-on bias bound, per axis (rad/s). Default 0.005.
    pub gyro_bias: f64,
    /// Gyro bias random walk (rad/s/√s). Default 1e-4.
    pub gyro_bias_walk: f64,
    /// Gyro range, per axis (rad/s): readings saturate there. Default 34.9 (±2000 °/s).
    pub gyro_range: f64,
    /// Accelerometer white noise (m/s²). Default 0.04.
    pub accel_noise: f64,
    /// Accelerometer turn-on bias bound, per axis (m/s²). Default 0.05.
    pub accel_bias: f64,
    /// Accelerometer bias random walk (m/s²/√s). Default 0.
    pub accel_bias_walk: f64,
    /// Accelerometer range, per axis (m/s²). Default 235 (±24 g).
    pub accel_range: f64,
    /// Turn-on biases: `false` draws each axis uniformly within ± its bound; `true` puts every
    /// axis at the bound with a random sign (the worst case of a data sheet). Default false.
    pub bias_at_bound: bool,
    /// The IMU also outputs its attitude w.r.t. gravity (arbitrary yaw). Default false (a
    /// BMI088 has none).
    pub orientation: bool,
    /// Noise of that attitude output, a random rotation vector per axis (rad). Default 0.003.
    pub orientation_noise: f64,
    /// Encoder resolution (bits per turn). Default 14.
    pub encoder_bits: u32,
    /// Encoder noise before quantisation (LSB). Default 1.
    pub encoder_noise_lsb: f64,
    /// The joint drives report rates too (exact plus `joint_rate_noise`). Default false.
    pub joint_rates: bool,
    /// Noise of reported joint rates (rad/s). Default 0.01.
    pub joint_rate_noise: f64,
    /// Multiplier on every noise standard deviation (–). Default 1.
    pub noise_scale: f64,
    /// Multiplier on every turn-on bias bound and random walk (–). Default 1.
    pub bias_scale: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            gyro_noise: 0.005,
            gyro_bias: 0.005,
            gyro_bias_walk: 1e-4,
            gyro_range: 34.9,
            accel_noise: 0.04,
            accel_bias: 0.05,
            accel_bias_walk: 0.0,
            accel_range: 235.0,
            bias_at_bound: false,
            orientation: false,
            orientation_noise: 0.003,
            encoder_bits: 14,
            encoder_noise_lsb: 1.0,
            joint_rates: false,
            joint_rate_noise: 0.01,
            noise_scale: 1.0,
            bias_scale: 1.0,
        }
    }
}

impl SensorConfig {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), SimError> {
        let nonneg = "[0, 1e3] (SI unit of the channel)";
        for (f, v) in [
            ("sensors.gyro_noise", self.gyro_noise),
            ("sensors.gyro_bias", self.gyro_bias),
            ("sensors.gyro_bias_walk", self.gyro_bias_walk),
            ("sensors.accel_noise", self.accel_noise),
            ("sensors.accel_bias", self.accel_bias),
            ("sensors.accel_bias_walk", self.accel_bias_walk),
            ("sensors.orientation_noise", self.orientation_noise),
            ("sensors.encoder_noise_lsb", self.encoder_noise_lsb),
            ("sensors.joint_rate_noise", self.joint_rate_noise),
            ("sensors.noise_scale", self.noise_scale),
            ("sensors.bias_scale", self.bias_scale),
        ] {
            check_range(f, v, 0.0, 1e3, nonneg)?;
        }
        check_range("sensors.gyro_range", self.gyro_range, 0.1, 1e4, "[0.1, 1e4] rad/s")?;
        check_range("sensors.accel_range", self.accel_range, 10.0, 1e5, "[10, 1e5] m/s²")?;
        check_range("sensors.encoder_bits", f64::from(self.encoder_bits), 6.0, 32.0, "[6, 32] bits")?;
        Ok(())
    }
}

/// The sensor model of one run: its turn-on biases, the random streams and the last velocity.
#[derive(Debug, Clone)]
pub struct SensorModel {
    cfg: SensorConfig,
    rng: Gaussian,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    yaw_offset: f64,
    v_prev: Vector3<f64>,
    lsb: f64,
}

/// Seed offset that keeps the sensor stream apart from the plant's legacy noise stream.
const SEED_SALT: u64 = 0x5E45_0125_D1A6_7A2B;

impl SensorModel {
    /// A model with turn-on biases and yaw offset drawn from `seed`; the robot starts at rest.
    pub fn new(cfg: SensorConfig, seed: u64) -> Result<Self, SimError> {
        cfg.validate()?;
        let mut rng = Gaussian::new(seed ^ SEED_SALT);
        let bias = |bound: f64, rng: &mut Gaussian| {
            let b = bound * cfg.bias_scale;
            Vector3::from_fn(|_, _| {
                let u = 2.0 * rng.uniform() - 1.0;
                if cfg.bias_at_bound {
                    b * u.signum()
                } else {
                    b * u
                }
            })
        };
        let gyro_bias = bias(cfg.gyro_bias, &mut rng);
        let accel_bias = bias(cfg.accel_bias, &mut rng);
        let yaw_offset = (2.0 * rng.uniform() - 1.0) * core::f64::consts::PI;
        Ok(Self {
            cfg,
            rng,
            gyro_bias,
            accel_bias,
            yaw_offset,
            v_prev: Vector3::zeros(),
            lsb: 2.0 * core::f64::consts::PI / 2f64.powi(cfg.encoder_bits as i32),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// Current gyro and accelerometer biases (body frame; rad/s, m/s²) — truth, for metrics.
    pub fn biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.gyro_bias, self.accel_bias)
    }

    /// The frame the sensors report at time `t` (s) for the plant state `m` after a step of `dt`
    /// (s; the COM acceleration is the step's velocity change over `dt`). `dt = 0` is a sample
    /// at rest (the robot held still before its release: no acceleration, no bias drift).
    pub fn sample(&mut self, plant: &Plant, m: &Measurement, t: f64, dt: f64) -> SensorFrame {
        let c = self.cfg;
        let s = c.noise_scale;
        let a = if dt > 0.0 { (m.velocity - self.v_prev) / dt } else { Vector3::zeros() };
        self.v_prev = m.velocity;
        if dt > 0.0 {
            let (wg, wa) =
                (c.gyro_bias_walk * c.bias_scale * dt.sqrt(), c.accel_bias_walk * c.bias_scale * dt.sqrt());
            let g = &mut self.rng;
            self.gyro_bias += Vector3::new(g.sample(wg), g.sample(wg), g.sample(wg));
            self.accel_bias += Vector3::new(g.sample(wa), g.sample(wa), g.sample(wa));
        }
        let rt = m.rotation.transpose();
        let f = rt * (a - plant.gravity_s());
        let g = &mut self.rng;
        let mut n3 = |std: f64| Vector3::new(g.sample(std * s), g.sample(std * s), g.sample(std * s));
        let sat = |v: Vector3<f64>, r: f64| v.map(|x| x.clamp(-r, r));
        let gyro = sat(m.omega + self.gyro_bias + n3(c.gyro_noise), c.gyro_range);
        let accel = sat(f + self.accel_bias + n3(c.accel_noise), c.accel_range);
        let quat = c.orientation.then(|| {
            let r_wb = world_from_slope(plant.slope()) * m.rotation;
            let noise = hrom::so3::exp(&n3(c.orientation_noise));
            let r = hrom::so3::rot_z(self.yaw_offset) * r_wb * noise;
            *UnitQuaternion::from_matrix(&r).quaternion()
        });
        let mut q = [0.0; N_JOINTS];
        let mut qd = [0.0; N_JOINTS];
        for leg in 0..N_LEGS {
            for j in 0..3 {
                let i = 3 * leg + j;
                let noisy = m.q[leg][j] + self.rng.sample(c.encoder_noise_lsb * s * self.lsb);
                q[i] = (noisy / self.lsb).round() * self.lsb;
                qd[i] = m.qd[leg][j] + self.rng.sample(c.joint_rate_noise * s);
            }
        }
        SensorFrame { t, imu: ImuSample { gyro, accel, quat }, q, qd: c.joint_rates.then_some(qd) }
    }
}

/// `R_WS`: slope frame S → the gravity-aligned world W, a rotation about y by −θ (DESIGN §2).
pub fn world_from_slope(slope_rad: f64) -> Matrix3<f64> {
    hrom::so3::rot_y(-slope_rad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PlantConfig;

    /// At rest on a 30° slope without noise or bias, the accelerometer reads gravity's reaction
    /// in the body frame and the encoders the joints to within half a count.
    #[test]
    fn noise_free_sensors_read_the_truth() {
        let plant = Plant::new(PlantConfig { slope_deg: 30.0, ..Default::default() }).unwrap();
        let cfg = SensorConfig { noise_scale: 0.0, bias_scale: 0.0, orientation: true, ..Default::default() };
        let mut s = SensorModel::new(cfg, 3).unwrap();
        let m = *plant.measurement();
        let f = s.sample(&plant, &m, 0.0, 0.0);
        let want = m.rotation.transpose() * -plant.gravity_s();
        assert!((f.imu.accel - want).norm() < 1e-12);
        assert!(f.imu.gyro.norm() < 1e-12);
        let lsb = 2.0 * core::f64::consts::PI / 16384.0;
        for leg in 0..4 {
            for j in 0..3 {
                assert!((f.q[3 * leg + j] - m.q[leg][j]).abs() <= 0.5 * lsb + 1e-15);
            }
        }
        // the orientation output's "up" is the body's up in W: tilted 30° from the body z
        let q = UnitQuaternion::from_quaternion(f.imu.quat.unwrap());
        let up_b = q.inverse() * Vector3::z();
        assert!((up_b.z.acos().to_degrees() - 30.0).abs() < 1e-9);
        assert!(f.qd.is_none());
    }

    #[test]
    fn same_seed_same_stream_and_bad_config_names_the_field() {
        let plant = Plant::new(PlantConfig::default()).unwrap();
        let m = *plant.measurement();
        let (mut a, mut b) = (
            SensorModel::new(SensorConfig::default(), 7).unwrap(),
            SensorModel::new(SensorConfig::default(), 7).unwrap(),
        );
        for k in 0..10 {
            let (fa, fb) =
                (a.sample(&plant, &m, k as f64 * 1e-3, 1e-3), b.sample(&plant, &m, k as f64 * 1e-3, 1e-3));
            assert_eq!(fa, fb);
        }
        let e = SensorModel::new(SensorConfig { gyro_noise: -1.0, ..Default::default() }, 0).unwrap_err();
        assert!(e.to_string().contains("sensors.gyro_noise"), "{e}");
        let e = SensorModel::new(SensorConfig { encoder_bits: 2, ..Default::default() }, 0).unwrap_err();
        assert!(e.to_string().contains("sensors.encoder_bits"), "{e}");
    }
}
