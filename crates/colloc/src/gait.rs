//! Gait schedules as data: per-leg duty factor and phase offset over a common period.
//!
//! Leg phase `ψ_i(t) = frac(t / period − phase_offset_i)`; the leg is in stance while
//! `ψ_i < duty_i` (touchdown at `ψ = 0`, lift-off at `ψ = duty`). Legs are indexed 0 FR, 1 FL, 2 HR, 3 HL.

use crate::error::{check_range, CollocError};
use hrom::N_LEGS;
use nalgebra::Vector3;

/// A periodic gait: one period, a duty factor and a phase offset per leg.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaitSchedule {
    /// Gait period (s). Default 0.5 (trot).
    pub period: f64,
    /// Stance fraction of the period per leg, in (0, 1]. Default 0.5 (trot).
    pub duty: [f64; N_LEGS],
    /// Phase (fraction of the period) at which each leg touches down, in [0, 1).
    /// Default trot: FR 0, FL 0.5, HR 0.5, HL 0 (pairs {FR, HL} and {FL, HR}).
    pub phase_offset: [f64; N_LEGS],
    /// Swing apex height normal to the slope (m). Default 0.06.
    pub swing_apex: f64,
}

impl Default for GaitSchedule {
    fn default() -> Self {
        Self::trot()
    }
}

fn frac(a: f64) -> f64 {
    a - a.floor()
}

/// Highest swing apex accepted (m): more than a leg's reach (0.38 m).
pub const SWING_APEX_MAX: f64 = 0.5;

impl GaitSchedule {
    /// Trot: period 0.5 s, duty 0.5, diagonal pairs {FR, HL}, {FL, HR} (DESIGN §3).
    pub fn trot() -> Self {
        Self { period: 0.5, duty: [0.5; N_LEGS], phase_offset: [0.0, 0.5, 0.5, 0.0], swing_apex: 0.06 }
    }

    /// Walking trot: the trot's pairs and period with duty 0.625, so that both pairs stand for
    /// one eighth of the period at each switch. With GRF linear between knots and contact
    /// switches on knots, the plain trot (duty 0.5) has an instant with no foot carrying force at
    /// every switch — thrust bridges it; without thrust the body drops and the trot falls. The
    /// four-foot overlap removes that instant (needs 8k intervals per period).
    pub fn walking_trot() -> Self {
        Self { duty: [0.625; N_LEGS], ..Self::trot() }
    }

    /// Crawl (one leg in swing at a time): period 1.0 s, duty 0.75, swing order HR, FR, HL, FL.
    pub fn crawl() -> Self {
        Self { period: 1.0, duty: [0.75; N_LEGS], phase_offset: [0.5, 0.0, 0.25, 0.75], swing_apex: 0.06 }
    }

    /// Standing: all feet in stance all the time.
    pub fn stand() -> Self {
        Self { period: 0.5, duty: [1.0; N_LEGS], phase_offset: [0.0; N_LEGS], swing_apex: 0.06 }
    }

    /// Checks the ranges and that every contact switch falls on the knot grid of
    /// `intervals_per_period` intervals per period (so that knots fall on contact switches).
    pub fn validate(&self, intervals_per_period: usize) -> Result<(), CollocError> {
        check_range("gait.period", self.period, self.period > 0.0, "> 0 s")?;
        check_range(
            "gait.swing_apex",
            self.swing_apex,
            (0.0..=SWING_APEX_MAX).contains(&self.swing_apex),
            "[0, 0.5] m (beyond a leg's reach)",
        )?;
        const DUTY: [&str; 4] = ["gait.duty[0]", "gait.duty[1]", "gait.duty[2]", "gait.duty[3]"];
        const OFF: [&str; 4] =
            ["gait.phase_offset[0]", "gait.phase_offset[1]", "gait.phase_offset[2]", "gait.phase_offset[3]"];
        let n = intervals_per_period as f64;
        for i in 0..N_LEGS {
            let d = self.duty[i];
            check_range(DUTY[i], d, d > 0.0 && d <= 1.0, "(0, 1]")?;
            let o = self.phase_offset[i];
            check_range(OFF[i], o, (0.0..1.0).contains(&o), "[0, 1)")?;
            let on_grid = |a: f64| ((a * n) - (a * n).round()).abs() < 1e-9;
            if !on_grid(o) {
                return Err(CollocError::InconsistentGait {
                    field: OFF[i],
                    reason: "touchdown does not fall on a knot (phase_offset * intervals_per_period must be an integer)",
                });
            }
            if !on_grid(d) {
                return Err(CollocError::InconsistentGait {
                    field: DUTY[i],
                    reason:
                        "lift-off does not fall on a knot (duty * intervals_per_period must be an integer)",
                });
            }
        }
        Ok(())
    }

    /// Phase of leg `leg` at time `t`, in [0, 1).
    pub fn phase(&self, leg: usize, t: f64) -> f64 {
        frac(t / self.period - self.phase_offset[leg])
    }

    /// Whether leg `leg` is in stance at time `t` (use an interval's midpoint time for intervals).
    pub fn in_stance(&self, leg: usize, t: f64) -> bool {
        self.phase(leg, t) < self.duty[leg] || self.duty[leg] >= 1.0
    }

    /// Stance duration of a leg (s).
    pub fn stance_duration(&self, leg: usize) -> f64 {
        self.duty[leg] * self.period
    }

    /// Swing duration of a leg (s).
    pub fn swing_duration(&self, leg: usize) -> f64 {
        (1.0 - self.duty[leg]) * self.period
    }

    /// Swing progress σ ∈ [0, 1] of a leg in swing at time `t` (0 at lift-off, 1 at touchdown).
    pub fn swing_progress(&self, leg: usize, t: f64) -> f64 {
        let sw = 1.0 - self.duty[leg];
        if sw <= 0.0 {
            return 0.0;
        }
        ((self.phase(leg, t) - self.duty[leg]) / sw).clamp(0.0, 1.0)
    }

    /// Time of the next touchdown of leg `leg` strictly after `t` − tiny (s).
    pub fn next_touchdown(&self, leg: usize, t: f64) -> f64 {
        let ph = self.phase(leg, t);
        let rem = if ph < 1e-12 { 0.0 } else { 1.0 - ph };
        t + rem * self.period
    }
}

/// Smoothstep `3s² − 2s³` (zero slope at both ends).
pub(crate) fn smoothstep(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Apex bump `16 s² (1 − s)²` (1 at s = 0.5, zero value and slope at both ends).
pub(crate) fn bump(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    16.0 * s * s * (1.0 - s) * (1.0 - s)
}

/// Swing foot reference between `start` (at progress `s0`) and `land` (at progress 1), S frame:
/// horizontal smoothstep, vertical apex bump plus a decaying correction so that it starts at `start`.
pub(crate) fn swing_reference(
    start: &Vector3<f64>,
    s0: f64,
    land: &Vector3<f64>,
    s: f64,
    apex: f64,
) -> Vector3<f64> {
    let den = (1.0 - smoothstep(s0)).max(1e-12);
    let sigma = ((smoothstep(s) - smoothstep(s0)) / den).clamp(0.0, 1.0);
    let mut p = start + (land - start) * sigma;
    p.z = apex * bump(s) + (1.0 - sigma) * (start.z - apex * bump(s0)) + sigma * land.z;
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trot_pairs() {
        let g = GaitSchedule::trot();
        g.validate(16).unwrap();
        assert!(g.in_stance(0, 0.01) && g.in_stance(3, 0.01));
        assert!(!g.in_stance(1, 0.01) && !g.in_stance(2, 0.01));
        assert!(g.in_stance(1, 0.26) && !g.in_stance(0, 0.26));
        assert!((g.next_touchdown(1, 0.0) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn crawl_valid_and_off_grid_rejected() {
        GaitSchedule::crawl().validate(16).unwrap();
        let mut g = GaitSchedule::trot();
        g.phase_offset[2] = 0.3;
        assert!(matches!(
            g.validate(16),
            Err(CollocError::InconsistentGait { field: "gait.phase_offset[2]", .. })
        ));
        g = GaitSchedule::trot();
        g.duty[0] = 1.5;
        assert!(matches!(g.validate(16), Err(CollocError::OutOfRange { field: "gait.duty[0]", .. })));
    }

    #[test]
    fn swing_reference_ends() {
        let a = Vector3::new(0.0, 0.0, 0.0);
        let b = Vector3::new(0.1, 0.0, 0.0);
        assert!((swing_reference(&a, 0.0, &b, 0.0, 0.06) - a).norm() < 1e-12);
        assert!((swing_reference(&a, 0.0, &b, 1.0, 0.06) - b).norm() < 1e-12);
        assert!((swing_reference(&a, 0.0, &b, 0.5, 0.06).z - 0.06).abs() < 1e-12);
    }
}
