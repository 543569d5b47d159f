//! The estimator on analytic cases: a robot standing on a tilted plane — attitude and slope exact
//! with perfect sensors, and to the noise with noisy ones; a robot set down on a slope starts
//! from the level prior θ̂ = 0 and finds the slope while it stands.
mod common;
use common::{at_rest, standing_attitude};
use nalgebra::Vector3;
use onboard::{ContactSchedule, Estimator, EstimatorSettings};

fn up_error(e: &onboard::Estimate, r_wb: &nalgebra::Matrix3<f64>) -> f64 {
    let up_est = e.rotation_o.transpose() * Vector3::z();
    let up_true = r_wb.transpose() * Vector3::z();
    up_est.dot(&up_true).clamp(-1.0, 1.0).acos()
}

/// Standing on 30°, 75° (turned 0.3 rad about the normal) and a 120° overhang with perfect
/// sensors: after the start-up the estimate is exact — roll/pitch w.r.t. gravity to 1e-7 rad
/// (round-off of 2000 gyro integrations and tilt corrections; measured 2.1e-8 at 120°),
/// the slope to 1e-6 rad (the prior's remnant), the COM's height above the foot plane to 1e-9 m,
/// and the body at rest.
#[test]
fn standing_on_a_tilted_plane_is_estimated_exactly() {
    let p = hrom::Params::husky();
    let q = Vector3::new(0.1, -0.05, 0.28);
    for (slope_deg, yaw) in [(30.0f64, 0.0), (75.0, 0.3), (120.0, 0.0)] {
        let r_wb = standing_attitude(slope_deg.to_radians(), yaw);
        let mut est = Estimator::new(EstimatorSettings::default(), &p, 0.015).unwrap();
        for k in 0..2000 {
            est.step(&at_rest(&p, &r_wb, &q, k as f64 * 1e-3), &ContactSchedule::STAND).unwrap();
        }
        let e = est.estimate();
        assert!(e.ready, "{slope_deg}°: not ready after 2 s");
        let plane_slope = e.slope_axes[(2, 2)].clamp(-1.0, 1.0).acos();
        // every foot at d(q) from its hip, the hips level in the body: the feet's plane is parallel
        // to the body's x-y plane, the COM `−(z_hip + d_z)` above it
        let d = hrom::kinematics::foot_from_hip(&q);
        assert!(up_error(e, &r_wb) < 1e-7, "{slope_deg}°: attitude error {}", up_error(e, &r_wb));
        assert!(
            (plane_slope - slope_deg.to_radians()).abs() < 1e-6,
            "{slope_deg}°: θ̂ = {}",
            plane_slope.to_degrees()
        );
        let height = -(p.hip_offset[0].z + d.z);
        assert!((e.height - height).abs() < 1e-9, "{slope_deg}°: height {} vs {height}", e.height);
        assert!(e.velocity_o.norm() < 1e-9 && e.position_o.norm() < 1e-9, "{slope_deg}°: moving");
        // the planner's slope is the one along the walking direction, the body's x: on a plane
        // turned by ψ, tan θ_x = tan θ cos ψ
        let along = (slope_deg.to_radians().tan() * yaw.cos()).atan();
        let along = if slope_deg > 90.0 { along + std::f64::consts::PI } else { along };
        assert!((e.slope - along).abs() < 1e-6, "{slope_deg}°: planning slope {} vs {along}", e.slope);
    }
}

/// The level prior: on a 45° plane θ̂ starts at 0 and reaches the slope while the robot stands
/// (the prior fades with `prior_s` = 20 ms; `ready` within 0.5 s of the first frame, the
/// closed loop's default start-up hold).
#[test]
fn the_slope_is_found_from_the_level_prior() {
    let p = hrom::Params::husky();
    let q = Vector3::new(0.0, 0.0, 0.3);
    let r_wb = standing_attitude(45f64.to_radians(), 0.0);
    let mut est = Estimator::new(EstimatorSettings::default(), &p, 0.015).unwrap();
    let mut first = None;
    let mut ready_at = None;
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        let e = est.step(&at_rest(&p, &r_wb, &q, t), &ContactSchedule::STAND).unwrap();
        let s = e.slope_axes[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees();
        if e.running && first.is_none() {
            first = Some(s);
        }
        if e.ready && ready_at.is_none() {
            ready_at = Some(t);
        }
    }
    // the first running step fits four footholds against the prior at full weight (0.1 m²
    // against the feet's 0.04 m² spread): θ̂ is held well short of the slope (measured 10.5°)
    let first = first.unwrap();
    assert!(first < 22.5, "θ̂ started at {first}°, not held by the level prior");
    let t_ready = ready_at.expect("never ready");
    assert!(t_ready <= 0.5, "ready only at {t_ready} s");
    let s = est.estimate().slope_axes[(2, 2)].acos().to_degrees();
    assert!((s - 45.0).abs() < 1e-4, "θ̂ = {s}°");
}

/// With the default sensor noise (gyro 0.005 rad/s, accelerometer 0.04 m/s² per sample) and a
/// turn-on gyro bias, standing still: the attitude stays within the noise — the calibration
/// at rest averages 250 samples (σ 0.04 / 9.81 / √250 = 2.6e-4 rad) — and θ̂ within 0.1°.
/// Measured: attitude error up to 9.9e-4 rad (bound 2e-3), θ̂ 0.037° off (bound 0.1°), gyro bias
/// 6.1e-4 rad/s off (bound 1e-3).
#[test]
fn noisy_sensors_at_rest_stay_within_the_noise() {
    let p = hrom::Params::husky();
    let q = Vector3::new(0.0, 0.0, 0.3);
    let r_wb = standing_attitude(30f64.to_radians(), 0.0);
    let mut est = Estimator::new(EstimatorSettings::default(), &p, 0.015).unwrap();
    let mut rng = 12345u64;
    let mut gauss = || {
        // Box–Muller on a 64-bit LCG
        let mut u = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((rng >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let bias = Vector3::new(0.004, -0.003, 0.002);
    let mut worst: f64 = 0.0;
    for k in 0..3000 {
        let mut f = at_rest(&p, &r_wb, &q, k as f64 * 1e-3);
        f.imu.gyro = bias + Vector3::new(gauss(), gauss(), gauss()) * 0.005;
        f.imu.accel += Vector3::new(gauss(), gauss(), gauss()) * 0.04;
        let e = est.step(&f, &ContactSchedule::STAND).unwrap();
        if e.ready {
            worst = worst.max(up_error(e, &r_wb));
        }
    }
    assert!(worst < 2e-3, "attitude error up to {worst} rad");
    let s = est.estimate().slope_axes[(2, 2)].acos().to_degrees();
    assert!((s - 30.0).abs() < 0.1, "θ̂ = {s}°");
    assert!((est.estimate().gyro_bias - bias).norm() < 1e-3, "gyro bias {}", est.estimate().gyro_bias);
}
