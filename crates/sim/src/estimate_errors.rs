//! How far the onboard estimate is from the plant's truth — measured, for the summary and the
//! log; the truth feeds these metrics only, never the controller.
//!
//! The estimator's odometry frame O is gravity-aligned with its origin at the start COM and its
//! yaw fixed by the start-up attitude (the smallest rotation levelling the body's measured
//! "up"). The true O is built the same way from the true start attitude, so a yaw error of the
//! estimator at start-up shows as position drift, as it would on the robot.
use crate::measurement::Measurement;
use crate::sensors::world_from_slope;
use nalgebra::{Matrix3, Vector3};
use onboard::attitude::shortest_arc;
use onboard::Estimate;

/// Accumulated estimation errors of a run (from release, t ≥ 0).
#[derive(Debug, Clone)]
pub struct EstimateErrors {
    r_os: Matrix3<f64>,
    p0: Vector3<f64>,
    slope: f64,
    foot_radius: f64,
    n: u64,
    sum_v2: f64,
    sum_h2: f64,
    sum_att2: f64,
    path: f64,
    last_p: Vector3<f64>,
    /// Last step's errors.
    pub last: StepErrors,
    /// Largest |θ̂ − θ| from t = 1 s on (rad).
    pub slope_error_max_after_1s: f64,
}

/// The estimation errors of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepErrors {
    /// Time (s).
    pub t: f64,
    /// True body velocity in O (m/s).
    pub velocity_true: Vector3<f64>,
    /// `‖v̂ − v‖` in O (m/s).
    pub velocity: f64,
    /// True COM height above the plane of the foot-ball centres (m).
    pub height_true: f64,
    /// `ĥ − h` (m).
    pub height: f64,
    /// Angle between the estimated and the true gravity direction in the body frame (rad).
    pub attitude: f64,
    /// True roll and pitch w.r.t. gravity, `R = R_z R_y R_x` (rad).
    pub roll_pitch_true: [f64; 2],
    /// Estimated roll and pitch (rad).
    pub roll_pitch: [f64; 2],
    /// Estimated ground-plane slope angle(n̂, e_z) (rad).
    pub slope_est: f64,
    /// True slope (rad).
    pub slope_true: f64,
    /// `|θ̂ − θ|` (rad).
    pub slope: f64,
    /// `‖p̂ − p‖` in O (m).
    pub position: f64,
}

fn roll_pitch(r: &Matrix3<f64>) -> [f64; 2] {
    [libm::atan2(r[(2, 1)], r[(2, 2)]), libm::asin((-r[(2, 0)]).clamp(-1.0, 1.0))]
}

impl EstimateErrors {
    /// Errors of a run on a slope of `slope_rad` whose robot is released at `start` (its true
    /// state, S frame), with ball feet of `foot_radius` (m).
    pub fn new(start: &Measurement, slope_rad: f64, foot_radius: f64) -> Self {
        let r_ws = world_from_slope(slope_rad);
        let r_wb = r_ws * start.rotation;
        let up_b = r_wb.transpose() * Vector3::z();
        let r_ob = shortest_arc(&up_b, &Vector3::z());
        // O from W: the yaw that the levelling rotation implies; S → O
        let r_os = r_ob * r_wb.transpose() * r_ws;
        Self {
            r_os,
            p0: start.position,
            slope: slope_rad,
            foot_radius,
            n: 0,
            sum_v2: 0.0,
            sum_h2: 0.0,
            sum_att2: 0.0,
            path: 0.0,
            last_p: start.position,
            last: StepErrors::default(),
            slope_error_max_after_1s: 0.0,
        }
    }

    /// Adds one step: the estimate `e` after the frame of the true state `m`, on a surface whose
    /// slope under the COM is `slope` (rad; the plane's angle, unsigned).
    pub fn update(&mut self, e: &Estimate, m: &Measurement, slope: f64) {
        self.slope = slope;
        let v_true = self.r_os * m.velocity;
        let p_true = self.r_os * (m.position - self.p0);
        let r_ob_true = self.r_os * m.rotation;
        let up_true = r_ob_true.transpose() * Vector3::z();
        let up_est = e.rotation_o.transpose() * Vector3::z();
        let att = libm::acos(up_true.dot(&up_est).clamp(-1.0, 1.0));
        let h_true = m.height - self.foot_radius;
        let slope_est = libm::acos(e.slope_axes[(2, 2)].clamp(-1.0, 1.0));
        let s = StepErrors {
            t: m.t,
            velocity_true: v_true,
            velocity: (e.velocity_o - v_true).norm(),
            height_true: h_true,
            height: e.height - h_true,
            attitude: att,
            roll_pitch_true: roll_pitch(&r_ob_true),
            roll_pitch: roll_pitch(&e.rotation_o),
            slope_est,
            slope_true: self.slope,
            slope: (slope_est - self.slope).abs(),
            position: (e.position_o - p_true).norm(),
        };
        self.n += 1;
        self.sum_v2 += s.velocity * s.velocity;
        self.sum_h2 += s.height * s.height;
        self.sum_att2 += s.attitude * s.attitude;
        self.path += (m.position - self.last_p).norm();
        self.last_p = m.position;
        if m.t >= 1.0 {
            self.slope_error_max_after_1s = self.slope_error_max_after_1s.max(s.slope);
        }
        self.last = s;
    }

    /// RMS of `‖v̂ − v‖` (m/s).
    pub fn velocity_rmse(&self) -> f64 {
        (self.sum_v2 / self.n.max(1) as f64).sqrt()
    }

    /// RMS of the height error (m).
    pub fn height_rmse(&self) -> f64 {
        (self.sum_h2 / self.n.max(1) as f64).sqrt()
    }

    /// RMS of the attitude (gravity direction) error (rad).
    pub fn attitude_rmse(&self) -> f64 {
        (self.sum_att2 / self.n.max(1) as f64).sqrt()
    }

    /// Final `‖p̂ − p‖` as a percentage of the path the COM travelled (%).
    pub fn position_drift_pct(&self) -> f64 {
        if self.path > 0.0 {
            100.0 * self.last.position / self.path
        } else {
            0.0
        }
    }

    /// Distance the true COM travelled (m).
    pub fn path_length(&self) -> f64 {
        self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hrom::so3;

    /// A perfect estimate has zero errors, on a slope and with the body pitched; known errors
    /// are measured as such.
    #[test]
    fn perfect_estimate_has_no_error() {
        let th = 0.7;
        let mut m = Measurement { rotation: so3::exp(&Vector3::new(0.0, 0.1, 0.0)), ..Default::default() };
        m.position = Vector3::new(0.0, 0.0, 0.27);
        let mut err = EstimateErrors::new(&m, th, 0.015);
        let r_ws = world_from_slope(th);
        let r_ob = shortest_arc(&((r_ws * m.rotation).transpose() * Vector3::z()), &Vector3::z());
        let r_os = r_ob * (r_ws * m.rotation).transpose() * r_ws;
        m.position += Vector3::new(0.5, 0.0, 0.0);
        m.velocity = Vector3::new(0.15, 0.0, 0.0);
        let n = r_os * Vector3::z();
        let e = Estimate {
            rotation_o: r_os * m.rotation,
            velocity_o: r_os * m.velocity,
            position_o: r_os * Vector3::new(0.5, 0.0, 0.0),
            height: 0.27 - 0.015,
            slope_axes: Matrix3::from_columns(&[Vector3::zeros(), Vector3::zeros(), n]),
            ..Default::default()
        };
        m.height = m.position.z;
        err.update(&e, &m, th);
        let s = err.last;
        assert!(
            s.velocity < 1e-12 && s.height.abs() < 1e-12 && s.attitude < 1e-7 && s.position < 1e-12,
            "{s:?}"
        );
        assert!(s.slope < 1e-7, "{s:?}");

        // Known errors read back as such: velocity 2 cm/s and position 1 cm off in O, height
        // 3 mm high, the attitude tilted by 0.01 rad about a horizontal axis of O (so "up" by
        // 0.01 rad), the plane's normal by 0.02 rad down the slope.
        let tilt = so3::exp(&Vector3::new(0.01, 0.0, 0.0));
        let bad = Estimate {
            rotation_o: tilt * e.rotation_o,
            velocity_o: e.velocity_o + Vector3::new(0.0, 0.02, 0.0),
            position_o: e.position_o + Vector3::new(0.0, 0.0, 0.01),
            height: e.height + 0.003,
            slope_axes: Matrix3::from_columns(&[
                Vector3::zeros(),
                Vector3::zeros(),
                so3::exp(&Vector3::new(0.0, -0.02, 0.0)) * n,
            ]),
            ..e
        };
        err.update(&bad, &m, th);
        let s = err.last;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(s.velocity, 0.02) && close(s.position, 0.01) && close(s.height, 0.003), "{s:?}");
        assert!(close(s.attitude, 0.01) && close(s.slope, 0.02), "{s:?}");
        // two steps, one perfect: the RMS is the error over √2
        assert!(close(err.velocity_rmse(), 0.02 / 2f64.sqrt()), "{}", err.velocity_rmse());
        assert!(close(err.height_rmse(), 0.003 / 2f64.sqrt()), "{}", err.height_rmse());
        assert!(close(err.attitude_rmse(), 0.01 / 2f64.sqrt()), "{}", err.attitude_rmse());
    }
}
