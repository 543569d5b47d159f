//! The summary of a run: one JSON object, every number measured in the plant.
use serde::{Deserialize, Serialize};

/// Metrics of one closed-loop run (DESIGN §7). Cone use is `‖f_t‖ / (μ f_n)` of the measured
/// contact force at every stance contact with `f_n ≥ 0.5 N` and every physics step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Summary {
    /// Slope angle θ (deg).
    pub slope_deg: f64,
    /// COM displacement up the slope, along x of S (m).
    pub climbed_m: f64,
    /// `climbed_m / sim_time_s` (m/s).
    pub mean_speed_mps: f64,
    /// Whether the robot fell (tilt, torso contact, slid down).
    pub fell: bool,
    /// Why it fell, or why the run ended early; empty if it did not.
    pub fall_reason: String,
    /// Largest friction-cone use over all loaded stance contacts and steps (–).
    pub max_cone_use: f64,
    /// Fraction of the loaded contact samples at the friction limit (cone use ≥ 0.999) (–). The
    /// plant's Coulomb contact can never exceed the cone, so `max_cone_use` saturates at 1 when a
    /// foot slides; this fraction and `max_slip_m` tell how often and how far.
    pub cone_limit_fraction: f64,
    /// Of those samples, how many were feet the plan had in swing (scuffing) (–).
    pub cone_limit_in_planned_swing: u64,
    /// 99th percentile of the cone use over the same samples (–).
    pub p99_cone_use: f64,
    /// Largest tangential displacement of a foot within one stance (m).
    pub max_slip_m: f64,
    /// Mean thrust magnitude (N).
    pub mean_thrust_n: f64,
    /// Peak thrust magnitude (N).
    pub peak_thrust_n: f64,
    /// Mean thrust over the robot's weight `m g` (–).
    pub thrust_share: f64,
    /// Largest |joint torque| applied (N·m).
    pub peak_joint_torque_nm: f64,
    /// Median MPC tick time (ms).
    pub mpc_ms_p50: f64,
    /// 99th percentile MPC tick time (ms).
    pub mpc_ms_p99: f64,
    /// Longest MPC tick (ms).
    pub mpc_ms_max: f64,
    /// The initialisation solve before t = 0, to convergence (ms); not in the percentiles.
    pub mpc_init_ms: f64,
    /// Number of MPC ticks in the percentiles (–).
    pub mpc_ticks: u64,
    /// Mean SCP iterations per MPC tick (–).
    pub scp_iterations_mean: f64,
    /// MPC ticks whose status was a QP failure (–).
    pub qp_failures: u64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall-clock time of the run (s).
    pub wall_time_s: f64,
    /// `sim_time_s / wall_time_s` (–).
    pub real_time_factor: f64,
    /// Seed of the run.
    pub seed: u64,
    /// Thrusters on.
    pub thrust: bool,
    /// Plant friction μ.
    pub mu: f64,
    /// Planning friction μ_plan.
    pub mu_plan: f64,
    /// Stance lean λ (–).
    pub lean: f64,
    /// The planner's COM height reference (m).
    pub reference_height_m: f64,
    /// Gait name.
    pub gait: String,
    /// The MPC's transcription: `torso` (default) or `full` (the paper's).
    pub mpc_formulation: String,
    /// Whether the target distance was reached.
    pub reached_distance: bool,
    /// How the run ended: `completed`, `time_cap`, `fell`, `interrupted`.
    pub end: String,
    /// Peak cone use per leg (FR, FL, HR, HL) (–).
    pub peak_cone_use_per_leg: [f64; 4],
    /// Peak |torque| per leg (N·m).
    pub peak_torque_per_leg_nm: [f64; 4],
    /// Number of completed stances measured.
    pub stances: usize,
    /// Counts of MPC statuses by name.
    pub mpc_status_counts: std::collections::BTreeMap<String, u64>,
}

/// The `q`-quantile (0–1) of `v` (sorted in place), nearest rank; 0 for an empty slice.
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[i]
}

impl Summary {
    /// A fixed-width table for the terminal.
    pub fn table(&self) -> String {
        let rows: Vec<(&str, String)> = vec![
            ("slope", format!("{:.1}°", self.slope_deg)),
            ("end", self.end.clone()),
            ("climbed", format!("{:.3} m", self.climbed_m)),
            ("mean speed", format!("{:.3} m/s", self.mean_speed_mps)),
            ("fell", if self.fell { format!("yes ({})", self.fall_reason) } else { "no".into() }),
            ("max cone use", format!("{:.3}", self.max_cone_use)),
            ("p99 cone use", format!("{:.3}", self.p99_cone_use)),
            (
                "at friction limit",
                format!("{:.2} % of loaded contact samples", self.cone_limit_fraction * 100.0),
            ),
            ("max slip / stance", format!("{:.2} mm", self.max_slip_m * 1e3)),
            ("thrust mean / peak", format!("{:.1} / {:.1} N", self.mean_thrust_n, self.peak_thrust_n)),
            ("thrust share", format!("{:.1} %", self.thrust_share * 100.0)),
            ("peak joint torque", format!("{:.2} N·m", self.peak_joint_torque_nm)),
            (
                "MPC p50 / p99 / max",
                format!(
                    "{:.2} / {:.2} / {:.2} ms ({} transcription)",
                    self.mpc_ms_p50, self.mpc_ms_p99, self.mpc_ms_max, self.mpc_formulation
                ),
            ),
            (
                "SCP iterations",
                format!("{:.2} per tick, {} QP failures", self.scp_iterations_mean, self.qp_failures),
            ),
            ("sim / wall", format!("{:.2} s / {:.2} s", self.sim_time_s, self.wall_time_s)),
            ("real-time factor", format!("{:.2}", self.real_time_factor)),
        ];
        let mut s = String::new();
        for (k, v) in rows {
            s.push_str(&format!("  {k:<22} {v}\n"));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles() {
        let mut v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&mut v, 0.5), 50.0);
        assert_eq!(quantile(&mut v, 0.99), 99.0);
        assert_eq!(quantile(&mut v, 1.0), 100.0);
        assert_eq!(quantile(&mut [], 0.5), 0.0);
    }
}
