//! Joint rates from the encoders: a per-joint α–β tracker (the steady-state Kalman filter of a
//! constant-velocity model). The encoders give angles only, quantised to 2π/2¹⁴ = 0.38 mrad; a
//! plain difference at 1 kHz would jump by 0.38 rad/s per count. The tracker's two poles sit at
//! `bandwidth` (critically damped): `α = 2 ζ ω Δt`, `β = (ω Δt)²` with ζ = 1.
//!
//! Two trackers run side by side on the same samples: one at `bandwidth_hz` for the stance
//! legs and the leg odometry, where the rates' noise turns into velocity error and foot slip,
//! and one at `swing_bandwidth_hz` for the swinging legs, whose light links and stiff Cartesian
//! PD need rates that lag little. A tracker's rate lags a change by 2/ω (the area of its error
//! over the change: 5.3 ms at 60 Hz, 3.2 ms at 100 Hz); with a drive whose torque lags too, the
//! swing loop's delay is the sum.
use crate::error::{check_range, OnboardError};
use crate::frame::N_JOINTS;
use serde::{Deserialize, Serialize};

/// Settings of the joint-rate filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointFilterSettings {
    /// Bandwidth ω of the rates of the stance legs and the leg odometry (Hz): higher lags less,
    /// lower rejects more quantisation noise. Default 60 (measured at 90° over four seeds, one
    /// tracker for every leg then: 40 Hz lets one stance in two runs slip 11–12 mm — the swing
    /// legs' damping acts on lagging rates —, 60–80 Hz 2.7–2.9 mm in every run, 100 Hz 12.9 mm
    /// in three of four — noise; with the swing on its own tracker, 80 Hz here slips over 1 cm
    /// at 105° in 5 of 6 seeds, 60 Hz in none).
    pub bandwidth_hz: f64,
    /// Bandwidth of the rates the swinging (and touchdown-seeking) legs' PD acts on (Hz). Default
    /// 100: the swing's stiff Cartesian PD on a light leg is the loop that a drive's torque lag
    /// destabilises, and the tracker's lag adds to the drive's (README, "What it survives": a
    /// first-order torque lag of 2 ms fails every run at 45° with 60 Hz here, 10 of 10; with
    /// 100 Hz 2 and 3 ms climb within 1 cm at 30–90° in every seed, 5 ms still fails). Without
    /// a lag: 0–135° within 1 cm in every seed of six as with 60 Hz; the six terrain profiles
    /// over seeds 0–31 192 runs completed and 118 within 1 cm against 190 and 110 (sign test
    /// p 0.23); the cost is the overhangs' slope estimate (120°: over 1° after the first second
    /// in 3 of six seeds against 1) and some slip at 45° → 20°. The thrust-less recipe keeps 60.
    pub swing_bandwidth_hz: f64,
}

impl Default for JointFilterSettings {
    fn default() -> Self {
        Self { bandwidth_hz: 60.0, swing_bandwidth_hz: 100.0 }
    }
}

impl JointFilterSettings {
    /// Checks the bandwidths (finite, in [1, 100] Hz: the α–β tracker is stable for
    /// `β < 4 − 2α`, i.e. ω Δt < 0.73; at 1 kHz 100 Hz gives ω Δt = 0.63).
    pub fn validate(&self) -> Result<(), OnboardError> {
        check_range("estimation.joints.bandwidth_hz", self.bandwidth_hz, 1.0, 100.0)?;
        check_range("estimation.joints.swing_bandwidth_hz", self.swing_bandwidth_hz, 1.0, 100.0)
    }
}

/// α–β trackers of the 12 joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFilter {
    omega: f64,
    q: [f64; N_JOINTS],
    qd: [f64; N_JOINTS],
    started: bool,
}

impl JointFilter {
    /// A filter of bandwidth `bandwidth_hz` (Hz); the first [`Self::update`] initialises it at
    /// rest.
    pub fn new(bandwidth_hz: f64) -> Self {
        Self {
            omega: 2.0 * core::f64::consts::PI * bandwidth_hz,
            q: [0.0; N_JOINTS],
            qd: [0.0; N_JOINTS],
            started: false,
        }
    }

    /// Takes one encoder sample `q` (rad) after a step `dt` (s) in which the joints were
    /// commanded to accelerate at `accel` (rad/s², the reference's; zero if unknown) — a known
    /// input that the prediction follows, so the tracker lags only the deviations from it.
    /// Returns the filtered angles and rates (rad, rad/s).
    pub fn update(
        &mut self,
        q: &[f64; N_JOINTS],
        accel: &[f64; N_JOINTS],
        dt: f64,
    ) -> (&[f64; N_JOINTS], &[f64; N_JOINTS]) {
        if !self.started {
            self.q = *q;
            self.qd = [0.0; N_JOINTS];
            self.started = true;
            return (&self.q, &self.qd);
        }
        // capped inside the stability region for a longer step than the rate was validated for
        let w = (self.omega * dt).min(0.63);
        let (alpha, beta) = (2.0 * w, w * w);
        for i in 0..N_JOINTS {
            let pred = self.q[i] + self.qd[i] * dt + 0.5 * accel[i] * dt * dt;
            let r = q[i] - pred;
            self.q[i] = pred + alpha * r;
            self.qd[i] += accel[i] * dt + beta / dt * r;
        }
        (&self.q, &self.qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joint moving at constant rate, seen through a 14-bit encoder: the tracker's rate
    /// converges to the true rate within a fraction of the quantisation step per sample.
    #[test]
    fn tracks_a_ramp_through_quantisation() {
        let lsb = 2.0 * core::f64::consts::PI / 16384.0;
        let mut f = JointFilter::new(JointFilterSettings::default().bandwidth_hz);
        let (rate, dt) = (1.3, 1e-3);
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let q_true = 0.2 + rate * k as f64 * dt;
            let q = [libm::round(q_true / lsb) * lsb; N_JOINTS];
            let (_, qd) = f.update(&q, &[0.0; N_JOINTS], dt);
            if k > 500 {
                worst = worst.max((qd[0] - rate).abs());
            }
        }
        // a count every 0.3 ms of motion; the 40 Hz tracker keeps the rate error below 0.1 rad/s
        // (measured worst 0.030 rad/s)
        assert!(worst < 0.1, "rate error {worst}");
    }

    /// The rate's lag behind a joint that starts to move: the area of its error over the rate,
    /// 2/ω (module docs; the discrete tracker to 1e-8 s) — 5.3 ms at 60 Hz, 3.2 ms at 100 Hz.
    #[test]
    fn the_rate_lags_two_over_omega() {
        for hz in [60.0, 100.0] {
            let mut f = JointFilter::new(hz);
            let (rate, dt) = (1.0, 1e-3);
            let mut area = 0.0;
            for k in 0..1000 {
                let q = [if k < 100 { 0.0 } else { rate * f64::from(k - 100) * dt }; N_JOINTS];
                let (_, qd) = f.update(&q, &[0.0; N_JOINTS], dt);
                if k >= 100 {
                    area += (rate - qd[0]) * dt;
                }
            }
            let lag = area / rate;
            let expected = 2.0 / (2.0 * core::f64::consts::PI * hz);
            assert!((lag - expected).abs() < 1e-3 * expected, "{hz} Hz: lag {lag} s, 2/ω = {expected} s");
        }
    }
}
