//! The summary of a run: one JSON object, every number measured in the plant — and its assembly
//! from the run's metrics, MPC tick statistics and estimation errors.
use crate::closed_loop::End;
use crate::controller::Controller;
use crate::scenario::Scenario;
use colloc::{Plan, ScpStatus};
use serde::{Deserialize, Serialize};
use sim::{Metrics, Plant};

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
    /// Of those samples, how many were feet the controller had in swing (scuffing, or a planned
    /// stance still seeking its touchdown) (–).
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
    /// Median and 90th percentile (nearest rank) over the stances of when the controller took
    /// the foot against its touchdown (ms; [`sim::StanceRecord::control_lag`]: positive late —
    /// a touchdown seek's gate, a foot down before its planned stance —, negative the stance
    /// control before the foot was down); `null` when no stance has a lag.
    pub control_lag_ms_p50: Option<f64>,
    /// See `control_lag_ms_p50`.
    pub control_lag_ms_p90: Option<f64>,
    /// Counts of MPC statuses by name.
    pub mpc_status_counts: std::collections::BTreeMap<String, u64>,
    /// What the controller knew: `kf` (the onboard estimator on the sensor frames, default) or
    /// `truth` (the plant's true state and slope, for comparison).
    pub estimator: String,
    /// RMS of `‖v̂ − v‖`, body velocity in O (m/s); `null` in `truth` mode.
    pub velocity_rmse_mps: Option<f64>,
    /// RMS of the COM height error above the ground (m).
    pub height_rmse_m: Option<f64>,
    /// RMS of the attitude error w.r.t. gravity (roll/pitch: the angle between the estimated
    /// and the true "up" in the body) (deg).
    pub attitude_rmse_deg: Option<f64>,
    /// Final `‖p̂ − p‖` in O as a percentage of the distance the COM travelled (%).
    pub position_drift_pct: Option<f64>,
    /// `|θ̂ − θ|` of the ground-plane estimate at the end (deg).
    pub slope_error_deg_final: Option<f64>,
    /// Largest `|θ̂ − θ|` from t = 1 s on (deg).
    pub slope_error_deg_max_after_1s: Option<f64>,
    /// Sensor frames (or references) the onboard controller rejected; each held the previous
    /// command (–).
    pub rejected_frames: u64,
    /// The three stances that slipped most (where to look in the log); every stance:
    /// `[output] stances` ([`crate::stances`]).
    pub worst_stances: Vec<StanceSlip>,
    /// The terrain's segments `[angle_deg, length_m]` (empty: the infinite slope of `slope_deg`).
    pub terrain: Vec<[f64; 2]>,
    /// Height the COM gained in the gravity-aligned world frame (m).
    pub elevation_gain_m: f64,
    /// Per terrain segment the robot reached (one row on a single slope).
    pub segments: Vec<SegmentRow>,
    /// Disturbances applied and the controller's answers ([`crate::faults`]).
    #[serde(default)]
    pub robustness: crate::faults::Robustness,
    /// Contact dropouts over all stances ([`sim::StanceRecord::dropouts`], –): a plant-fidelity
    /// flag — the soft contact chattering at the solver substep makes a foot slide below μ.
    #[serde(default)]
    pub contact_dropouts: u64,
    /// Stances with at least [`CHATTERING_DROPOUTS`] dropouts (–).
    #[serde(default)]
    pub chattering_stances: u64,
}

/// Dropouts from which a stance counts as chattering (–), per stance whatever its length (a
/// count, not a rate: a long stance — the start-up stand, a slow gait — that settles a few
/// times more may count too): a foot settling drops out a few times at most; measured in the
/// thrust-less recipe's stances on a 30° ramp, 8 and 52 in two stances of one foot chattering,
/// at most 3 per quarter second in the truth mode's same run.
pub const CHATTERING_DROPOUTS: u32 = 5;

/// What the run did on one terrain segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SegmentRow {
    /// Segment index (0 = the first).
    pub segment: usize,
    /// Its slope angle (deg).
    pub angle_deg: f64,
    /// Time the COM spent over it (s).
    pub time_s: f64,
    /// Largest slip of a stance that touched down on it (mm).
    pub max_slip_mm: f64,
    /// Share of the loaded contact samples on it at the friction limit (–).
    pub cone_limit_fraction: f64,
    /// Mean thrust over it over the weight (–).
    pub thrust_share: f64,
}

/// One stance and its slip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct StanceSlip {
    /// Leg (0 FR, 1 FL, 2 HR, 3 HL).
    pub leg: usize,
    /// Touchdown (s).
    pub t_start_s: f64,
    /// Lift-off (s).
    pub t_end_s: f64,
    /// Largest tangential foot displacement in it (mm).
    pub slip_mm: f64,
    /// Its contact dropouts ([`sim::StanceRecord::dropouts`], –).
    #[serde(default)]
    pub dropouts: u32,
}

/// Statistics of the MPC ticks of a run (the initialisation solve excluded).
#[derive(Default)]
pub(crate) struct TickStats {
    mpc_ms: Vec<f64>,
    scp_iters: u64,
    qp_failures: u64,
    statuses: std::collections::BTreeMap<String, u64>,
}

impl TickStats {
    pub(crate) fn record(&mut self, plan: &Plan) {
        let r = &plan.report;
        self.record_tick(r.solve_time_s * 1e3, r.scp_iterations as u64, r.status.as_str());
    }

    /// One tick from its parts: solve time (ms), SCP iterations, status name
    /// ([`ScpStatus::as_str`]) — what the plant side of `wair-cli control` receives.
    pub(crate) fn record_tick(&mut self, solve_ms: f64, scp_iterations: u64, status: &str) {
        self.mpc_ms.push(solve_ms);
        self.scp_iters += scp_iterations;
        if status == ScpStatus::QpFailed.as_str() {
            self.qp_failures += 1;
        }
        *self.statuses.entry(status.to_string()).or_default() += 1;
    }
}

/// What the summary takes from the controller: the estimation errors (if an estimator ran) and
/// the frames the onboard controller rejected.
pub(crate) trait EstimatorRecord {
    /// The estimate-vs-truth errors, if an onboard estimator ran.
    fn estimate_errors(&self) -> Option<&sim::EstimateErrors>;
    /// Sensor frames (or references) the onboard controller rejected.
    fn rejected_frames(&self) -> u64;
}

impl EstimatorRecord for Controller {
    fn estimate_errors(&self) -> Option<&sim::EstimateErrors> {
        self.kf().and_then(|c| c.errors.as_ref())
    }

    fn rejected_frames(&self) -> u64 {
        self.kf().map(|c| c.onboard.rejected_frames()).unwrap_or(0)
    }
}

/// Everything a finished run hands to [`Summary::assemble`].
pub(crate) struct RunRecord<'a> {
    pub(crate) scenario: &'a Scenario,
    pub(crate) plant: &'a Plant,
    pub(crate) metrics: &'a Metrics,
    pub(crate) stats: &'a mut TickStats,
    pub(crate) controller: &'a dyn EstimatorRecord,
    pub(crate) climbed_m: f64,
    pub(crate) start: &'a sim::Measurement,
    pub(crate) init_ms: f64,
    pub(crate) wall_s: f64,
    pub(crate) end: &'a End,
    pub(crate) robustness: crate::faults::Robustness,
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

impl RunRecord<'_> {
    /// The end of a run's loop (in process or over the pipes): the per-stance CSV where the
    /// scenario asks for it ([`crate::stances`]), then the summary.
    ///
    /// # Errors
    /// [`crate::error::RunError::Stances`] if the CSV cannot be written.
    pub(crate) fn finish(self) -> Result<Summary, crate::error::RunError> {
        if let Some(p) = &self.scenario.output.stances {
            crate::stances::write(p, self.metrics, self.plant)?;
        }
        Ok(Summary::assemble(self))
    }
}

impl Summary {
    /// The summary of a finished run.
    pub(crate) fn assemble(r: RunRecord<'_>) -> Self {
        let (sc, m, stats) = (r.scenario, r.metrics, r.stats);
        let sim_time = r.plant.time();
        let weight = r.plant.total_mass() * r.plant.params().gravity;
        let n_ticks = stats.mpc_ms.len().max(1) as f64;
        let mean_thrust = m.mean_thrust();
        let mut cone_samples = m.cone_samples.clone();
        let errors = r.controller.estimate_errors();
        let deg = f64::to_degrees;
        let mut worst = m.stances.clone();
        worst.sort_by(|a, b| b.max_slip.total_cmp(&a.max_slip));
        let mut lags = m.control_lags();
        // whole physics steps apart: to the microsecond, without the times' round-off
        let lag_ms =
            |lags: &mut [f64], q: f64| (!lags.is_empty()).then(|| (quantile(lags, q) * 1e6).round() / 1e3);
        Summary {
            slope_deg: sc.start_slope_deg(),
            climbed_m: r.climbed_m,
            mean_speed_mps: if sim_time > 0.0 { r.climbed_m / sim_time } else { 0.0 },
            fell: matches!(r.end, End::Fell(_)),
            fall_reason: match r.end {
                End::Fell(reason) => reason.clone(),
                End::TimeCap => format!("time cap {} s reached before {} m", sc.duration_s, sc.distance_m),
                End::Interrupted => "interrupted".into(),
                End::Completed => String::new(),
            },
            max_cone_use: m.max_cone_use(),
            cone_limit_fraction: m.cone_limit_fraction(),
            cone_limit_in_planned_swing: m.at_limit[0],
            p99_cone_use: quantile(&mut cone_samples, 0.99),
            max_slip_m: m.max_slip(),
            mean_thrust_n: mean_thrust,
            peak_thrust_n: m.peak_thrust,
            thrust_share: mean_thrust / weight,
            peak_joint_torque_nm: m.peak_torque_overall(),
            mpc_ms_p50: quantile(&mut stats.mpc_ms, 0.5),
            mpc_ms_p99: quantile(&mut stats.mpc_ms, 0.99),
            mpc_ms_max: stats.mpc_ms.iter().copied().fold(0.0, f64::max),
            mpc_init_ms: r.init_ms,
            mpc_ticks: stats.mpc_ms.len() as u64,
            scp_iterations_mean: stats.scp_iters as f64 / n_ticks,
            qp_failures: stats.qp_failures,
            sim_time_s: sim_time,
            wall_time_s: r.wall_s,
            real_time_factor: if r.wall_s > 0.0 { sim_time / r.wall_s } else { 0.0 },
            seed: sc.seed,
            thrust: sc.thrust,
            mu: sc.mu,
            mu_plan: sc.mu_plan,
            lean: sc.lean,
            reference_height_m: sc.mpc.problem.reference.height,
            gait: sc.gait.as_str().into(),
            mpc_formulation: sc.mpc.problem.formulation.as_str().into(),
            reached_distance: matches!(r.end, End::Completed),
            end: match r.end {
                End::Completed => "completed",
                End::TimeCap => "time_cap",
                End::Fell(_) => "fell",
                End::Interrupted => "interrupted",
            }
            .into(),
            peak_cone_use_per_leg: m.peak_cone_use,
            peak_torque_per_leg_nm: m.peak_torque.map(|t| t.amax()),
            stances: m.stances.len(),
            control_lag_ms_p50: lag_ms(&mut lags, 0.5),
            control_lag_ms_p90: lag_ms(&mut lags, 0.9),
            mpc_status_counts: stats.statuses.clone(),
            estimator: sc.estimator.name().into(),
            velocity_rmse_mps: errors.map(|e| e.velocity_rmse()),
            height_rmse_m: errors.map(|e| e.height_rmse()),
            attitude_rmse_deg: errors.map(|e| deg(e.attitude_rmse())),
            position_drift_pct: errors.map(|e| e.position_drift_pct()),
            slope_error_deg_final: errors.map(|e| deg(e.last.slope)),
            slope_error_deg_max_after_1s: errors.map(|e| deg(e.slope_error_max_after_1s)),
            rejected_frames: r.controller.rejected_frames(),
            terrain: sc.terrain.segments.clone(),
            elevation_gain_m: {
                let w = sim::sensors::world_from_slope(r.plant.slope());
                (w * r.plant.measurement().position).z - (w * r.start.position).z
            },
            segments: m
                .segments
                .iter()
                .enumerate()
                .filter(|(_, g)| g.steps > 0 || g.loaded > 0)
                .map(|(k, g)| SegmentRow {
                    segment: k,
                    angle_deg: r
                        .plant
                        .terrain()
                        .facets()
                        .get(k)
                        .map_or(sc.slope_deg, |f| f.angle.to_degrees()),
                    time_s: g.steps as f64 * r.plant.dt(),
                    max_slip_mm: g.max_slip * 1e3,
                    cone_limit_fraction: g.at_limit as f64 / g.loaded.max(1) as f64,
                    thrust_share: g.thrust_sum / g.steps.max(1) as f64 / weight,
                })
                .collect(),
            robustness: r.robustness,
            worst_stances: worst
                .iter()
                .take(3)
                .map(|s| StanceSlip {
                    leg: s.leg,
                    t_start_s: s.t_start,
                    t_end_s: s.t_end,
                    slip_mm: s.max_slip * 1e3,
                    dropouts: s.dropouts,
                })
                .collect(),
            contact_dropouts: m.stances.iter().map(|s| u64::from(s.dropouts)).sum(),
            chattering_stances: m.stances.iter().filter(|s| s.dropouts >= CHATTERING_DROPOUTS).count() as u64,
        }
    }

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
            (
                "contact dropouts",
                format!(
                    "{} ({} stances chattering, ≥ {CHATTERING_DROPOUTS} each)",
                    self.contact_dropouts, self.chattering_stances
                ),
            ),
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
        let mut rows = rows;
        rows.push(("estimator", self.estimator.clone()));
        if let (Some(v), Some(h), Some(a)) =
            (self.velocity_rmse_mps, self.height_rmse_m, self.attitude_rmse_deg)
        {
            rows.push((
                "estimate RMSE",
                format!("velocity {:.4} m/s, height {:.2} mm, attitude {:.3}°", v, h * 1e3, a),
            ));
        }
        if let (Some(f), Some(m), Some(d)) =
            (self.slope_error_deg_final, self.slope_error_deg_max_after_1s, self.position_drift_pct)
        {
            rows.push(("slope error", format!("{f:.3}° at the end, {m:.3}° max after 1 s")));
            rows.push(("position drift", format!("{d:.2} % of the distance travelled")));
        }
        if self.rejected_frames > 0 {
            rows.push(("rejected frames", format!("{}", self.rejected_frames)));
        }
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
