//! The closed loop (DESIGN §6): plant, sensors and the onboard controller at the physics rate,
//! the MPC at `mpc_rate_hz` on its own thread, the plan computed at MPC tick k applied from tick
//! k+1 (computational delay, default on).
//!
//! Start-up: before time starts the robot is held still at its start posture (`kf` mode, for
//! `startup_hold_s`: the estimator calibrates and finds the ground), then the planner solves once
//! from the estimate — the controller's initialisation, as on the robot before it is released;
//! that plan is active from t = 0. From then on every plan pays the delay.
//!
//! Per physics step: the controller observes (sensor frame → estimate, or the truth in `truth`
//! mode); at an MPC tick the plan in flight is collected and activated and a new solve is
//! started from the estimate; the controller acts on the active plan; the plant steps; the
//! metrics and the log take the plant's truth.
use crate::controller::Controller;
use crate::faults::{PlanTiming, Robustness, World};
use crate::recorder::Recorder;
use crate::scenario::Scenario;
use crate::stepper::{Stepper, Timing};
use crate::summary::{RunRecord, Summary};
use crate::RunError;
use sim::{Metrics, Plant, PlantInput};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use wairlog::{LogWriter, RunEnd};

/// Hooks of a run: a progress callback and an interrupt flag (Ctrl-C).
#[derive(Default)]
pub struct RunHooks<'a> {
    /// Called about every 0.1 s of simulated time with `(t, climbed_m)`.
    pub progress: Option<&'a (dyn Fn(f64, f64) + Sync)>,
    /// When set, the run stops at the next step and the log is finished as interrupted.
    pub interrupt: Option<&'a AtomicBool>,
    /// Live view: the log also goes to this Foxglove WebSocket server, paced to its rate.
    pub live: Option<&'a wairlog::LiveServer>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The metrics.
    pub summary: Summary,
    /// Path of the finished MCAP log, if one was written.
    pub log: Option<std::path::PathBuf>,
}

/// How a run ended.
pub(crate) enum End {
    Completed,
    TimeCap,
    Fell(String),
    Interrupted,
}

/// Runs one scenario: validates it, builds plant, controller and MPC, opens the log (if any),
/// runs to the distance or the time cap, writes the summary JSON and returns it. The log is
/// finished on success, on a fall, on an error (status `error`) and on interrupt.
pub fn run(scenario: &Scenario, hooks: &RunHooks) -> Result<RunOutput, RunError> {
    scenario.validate()?;
    let summary_path = scenario.summary_path();
    // Fail early on an unwritable summary path, before any simulation time is spent.
    outfile::check(&summary_path)?;
    check_stances_path(scenario)?;
    let writer = match scenario.mcap_path() {
        // Live view: the writer logs into the server's context and paces itself.
        Some(p) => Some(LogWriter::create_with(
            &p,
            wairlog::LogOptions { live: hooks.live.cloned(), ..Default::default() },
        )?),
        None => None,
    };
    let plant =
        Plant::with_model(scenario.plant_config(), scenario.terrain()?, &scenario.disturbances.model)?;
    let mut recorder = writer.map(|w| Recorder::new(w, &plant, scenario.mu));
    if let Some(r) = recorder.as_mut() {
        r.set_config(serde_json::to_string(scenario).unwrap_or_default());
    }
    let result = simulate(scenario, plant, recorder.as_mut(), hooks);
    conclude(result, recorder, &summary_path)
}

/// The end of a run, in-process or driven over pipes: the log finished with the run's end
/// (status `error` and the error returned if the run failed), then the summary written.
pub(crate) fn conclude(
    result: Result<(Summary, End), RunError>,
    recorder: Option<Recorder>,
    summary_path: &Path,
) -> Result<RunOutput, RunError> {
    let (summary, end) = match result {
        Ok(v) => v,
        Err(e) => {
            if let Some(r) = recorder {
                let _ = r.finish(RunEnd::Error { msg: e.to_string() });
            }
            return Err(e);
        }
    };
    let log = match recorder {
        Some(r) => Some(r.finish(match &end {
            End::Completed | End::TimeCap => RunEnd::Completed,
            End::Fell(reason) => RunEnd::Fell { reason: reason.clone() },
            End::Interrupted => RunEnd::Interrupted,
        })?),
        None => None,
    };
    write_summary(summary_path, &summary)?;
    Ok(RunOutput { summary, log })
}

/// Writes the summary as JSON under the path policy of [`outfile`] (a regular file atomically,
/// through `<path>.partial` and a rename; `-`, a FIFO or a device directly).
///
/// # Errors
/// [`RunError::NonFinite`] naming a summary field that is NaN or infinite (nothing is written);
/// [`RunError::Summary`] naming the path if it cannot be written.
pub fn write_summary(path: &std::path::Path, s: &Summary) -> Result<(), RunError> {
    let text = outfile::json::to_string_pretty(s).map_err(|e| match e {
        outfile::json::Error::NonFinite(n) => RunError::NonFinite(n),
        outfile::json::Error::Encode(e) => {
            RunError::Summary(outfile::Error::io(path, outfile::Op::Write, std::io::Error::other(e)))
        }
    })?;
    outfile::write(path, (text + "\n").as_bytes())?;
    Ok(())
}

fn simulate(
    sc: &Scenario,
    mut plant: Plant,
    mut rec: Option<&mut Recorder>,
    hooks: &RunHooks,
) -> Result<(Summary, End), RunError> {
    let wall = Instant::now();
    // the controller's model is the nominal one, whatever [disturbances.model] does to the plant
    let params = sc.nominal_params();
    let plan_timing = PlanTiming::new(&sc.disturbances.timing, sc.seed, plant.dt());
    let mut stepper = Stepper::new(sc, &params, plant.slope(), Timing::of(sc))?.with_plan_timing(plan_timing);
    let mut ctl = Controller::new(sc, &plant)?;
    let dt = plant.dt();
    let series_every = ((1.0 / (sc.output.series_hz() * dt)).round() as u64).max(1);
    let scene_every = ((1.0 / (sc.output.scene_hz() * dt)).round() as u64).max(1);
    let mut metrics = metrics_for(sc, &plant);
    let mut steps: u64 = 0;
    let start = *plant.measurement();
    let rule = EndRule::new(sc, &plant);
    let mut world = World::new(&sc.disturbances, sc.seed)?;

    // Initialisation solve (before t = 0, see the module docs); not counted in the tick latency.
    let input0 = ctl.start(&mut plant)?;
    stepper.start(0.0, &input0)?;
    if let Some(r) = rec.as_deref_mut() {
        r.mpc(0.0, stepper.plan())?;
    }
    let mut input = PlantInput::default();
    let end = loop {
        let t = plant.time();
        if hooks.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            break End::Interrupted;
        }
        ctl.observe(&mut plant, stepper.active())?;
        if let (Some(t_tick), Some(r)) = (stepper.step(t, || ctl.estimate(&plant))?, rec.as_deref_mut()) {
            r.mpc(t_tick, stepper.plan())?;
        }
        let planned_stance = ctl.act(&plant, stepper.active(), &params, sc.thrust, &mut input)?;
        let applied = world.actuate(&mut plant, &input, &mut ctl);
        plant.step(&applied)?;
        steps += 1;
        let meas = plant.measurement();
        metrics.update(meas, plant.applied(), planned_stance);
        if let Some(r) = rec.as_deref_mut() {
            if steps % series_every == 0 {
                r.series(meas, plant.applied())?;
                if let Some(e) = ctl.estimate_sample(plant.config().foot_radius) {
                    r.estimate(&e)?;
                }
            }
            if steps % scene_every == 0 {
                r.scene(&plant, meas, plant.applied(), Some(stepper.plan()))?;
            }
        }
        if let Some(end) = rule.after_step(&plant, hooks, steps) {
            break end;
        }
    };
    // A solve still in flight when the run ends is joined and dropped.
    let robustness = Robustness::record(sc, &plant, &world, stepper.plan_timing(), &ctl);
    let (mut stats, init_ms) = stepper.finish();
    metrics.finish();
    let record = RunRecord {
        scenario: sc,
        plant: &plant,
        metrics: &metrics,
        stats: &mut stats,
        controller: &ctl,
        climbed_m: rule.climbed(&plant),
        start: &start,
        init_ms,
        wall_s: wall.elapsed().as_secs_f64(),
        end: &end,
        robustness,
    };
    Ok((record.finish()?, end))
}

/// The metrics of a run on `plant` (the in-process loop and the one driven over pipes share
/// it): the plant's μ, each terrain segment's own where it has one, stances released after 3
/// steps without contact.
pub(crate) fn metrics_for(sc: &Scenario, plant: &Plant) -> Metrics {
    Metrics::new(sc.mu, 3).with_segment_mu(plant.terrain().facets().iter().map(|f| f.mu).collect())
}

/// Fails early on an unwritable `[output] stances` path.
pub(crate) fn check_stances_path(sc: &Scenario) -> Result<(), RunError> {
    match &sc.output.stances {
        Some(p) => outfile::check(p).map(|_| ()).map_err(RunError::Stances),
        None => Ok(()),
    }
}

/// When a run ends, judged after every physics step on the plant's truth (the in-process loop
/// and the one driven over pipes share it): a fall — torso contact, tilt beyond `fall_tilt_deg`
/// from the normal of the surface under the COM, or sliding `fall_slide_m` back along the
/// surface —, `distance_m` climbed along the surface, or the `duration_s` cap.
pub(crate) struct EndRule {
    cos_tilt_max: f64,
    slide_m: f64,
    distance_m: f64,
    /// `duration_s` less half a step (s): the step that reaches the cap ends the run.
    time_cap_s: f64,
    /// Arc length of the start (m).
    start_arc_m: f64,
}

impl EndRule {
    /// The rule of `sc` for a run starting from the plant's current state.
    pub(crate) fn new(sc: &Scenario, plant: &Plant) -> Self {
        Self {
            cos_tilt_max: sc.fall_tilt_deg.to_radians().cos(),
            slide_m: sc.fall_slide_m,
            distance_m: sc.distance_m,
            time_cap_s: sc.duration_s - 0.5 * plant.dt(),
            start_arc_m: plant.measurement().arc_length,
        }
    }

    /// The distance travelled along the surface since the start (m; negative: slid back).
    pub(crate) fn climbed(&self, plant: &Plant) -> f64 {
        plant.measurement().arc_length - self.start_arc_m
    }

    /// After physics step `steps`: the progress hook every 100 steps, then the run's end if this
    /// step ended it.
    pub(crate) fn after_step(&self, plant: &Plant, hooks: &RunHooks, steps: u64) -> Option<End> {
        let climbed = self.climbed(plant);
        if let Some(p) = hooks.progress {
            if steps % 100 == 0 {
                p(plant.time(), climbed);
            }
        }
        if let Some(end) = self.fall(plant.measurement(), plant.terrain(), climbed) {
            return Some(end);
        }
        if climbed >= self.distance_m {
            return Some(End::Completed);
        }
        if plant.time() >= self.time_cap_s {
            return Some(End::TimeCap);
        }
        None
    }

    fn fall(&self, m: &sim::Measurement, terrain: &sim::Terrain, climbed: f64) -> Option<End> {
        let up = if terrain.is_single() {
            m.rotation[(2, 2)]
        } else {
            (m.rotation * nalgebra::Vector3::z()).dot(&terrain.facets()[m.segment].normal)
        };
        if m.torso_contact {
            return Some(End::Fell("torso touched the slope".into()));
        }
        if up < self.cos_tilt_max {
            return Some(End::Fell(format!(
                "torso tilted {:.0}° from the surface normal",
                up.clamp(-1.0, 1.0).acos().to_degrees()
            )));
        }
        if climbed < -self.slide_m {
            return Some(End::Fell(format!("slid {:.2} m back down the surface", -climbed)));
        }
        None
    }
}
