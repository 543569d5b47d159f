//! The plant side of the process boundary: the closed loop's simulated world — the Rapier
//! plant, the sensor model, the metrics, the fall rule, the summary and the log of
//! [`crate::closed_loop`] — driving a controller in another process (`wair-cli control`) over
//! the line protocol of [`crate::protocol`].
//!
//! What `simulate` does in process, this does through a pipe: the start-up hold
//! (`startup_hold_s` of frames at `t < 0` with the plant not stepping), then per physics step
//! one sensor frame out, one command back, the command applied ([`PlantInput::from_command`])
//! and the plant stepped. The controller is asked for diagnostics (the estimate, the planned
//! contacts, its MPC ticks) so the summary is scored by the same code ([`sim::Metrics`],
//! [`sim::EstimateErrors`], [`Summary`]); in the default lockstep timing it equals
//! `simulate`'s bit for bit (timing fields aside). The plant-side log has the plant's truth
//! (series, scene, `/estimate`) but no `/mpc` or `/plan`: those are in the controller's log.
use crate::closed_loop::{conclude, End, EndRule, RunHooks, RunOutput};
use crate::protocol::{
    self, ClientHello, EstimateDiag, FrameLine, LineError, Reply, Status, PROTOCOL_VERSION,
};
use crate::recorder::Recorder;
use crate::scenario::Scenario;
use crate::summary::{EstimatorRecord, RunRecord, Summary, TickStats};
use crate::RunError;
use sim::{EstimateErrors, Plant, PlantInput, SensorModel};
use std::io::{BufRead, Write};
use std::sync::atomic::Ordering;
use std::time::Instant;
use wairlog::LogWriter;

/// What went wrong on the link to the controller process.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// Reading or writing the pipe failed.
    #[error("pipe: {0}")]
    Io(#[from] std::io::Error),
    /// The controller closed its output.
    #[error("the controller closed its output {when}")]
    Closed {
        /// When.
        when: &'static str,
    },
    /// A line from the controller that is not what the protocol says.
    #[error("reply {line}: {source}")]
    Reply {
        /// Line number (1 = the hello).
        line: u64,
        /// The decoding error.
        source: serde_json::Error,
    },
    /// The controller refused a line.
    #[error("the controller refused line {line}: {error}")]
    Refused {
        /// Line number.
        line: u64,
        /// Its answer.
        error: LineError,
    },
    /// The controller runs with other settings than this plant.
    #[error("the controller's {field} is {theirs}, this plant's {ours}")]
    Mismatch {
        /// Which setting.
        field: &'static str,
        /// This side's value.
        ours: f64,
        /// The controller's value.
        theirs: f64,
    },
    /// A reply without the diagnostics the summary needs.
    #[error("reply {line} carries no diagnostics")]
    NoDiagnostics {
        /// Line number.
        line: u64,
    },
}

/// The two ends of the pipe and a line counter.
struct Link<R: BufRead, W: Write> {
    reader: R,
    writer: W,
    line: String,
    n: u64,
}

impl<R: BufRead, W: Write> Link<R, W> {
    fn send(&mut self, text: &str) -> Result<(), LinkError> {
        self.writer.write_all(text.as_bytes())?;
        self.writer.write_all(b"\n")?;
        self.writer.flush()?;
        self.n += 1;
        Ok(())
    }

    fn receive(&mut self, when: &'static str) -> Result<&str, LinkError> {
        self.line.clear();
        if self.reader.read_line(&mut self.line)? == 0 {
            return Err(LinkError::Closed { when });
        }
        Ok(self.line.trim_end())
    }

    /// One frame out, its reply back.
    fn exchange(&mut self, frame: &onboard::SensorFrame) -> Result<Reply, LinkError> {
        let text = serde_json::to_string(&FrameLine::from(frame))
            .map_err(|source| LinkError::Reply { line: self.n + 1, source })?;
        self.send(&text)?;
        let n = self.n;
        let reply: Reply = serde_json::from_str(self.receive("during the run")?)
            .map_err(|source| LinkError::Reply { line: n, source })?;
        Ok(reply)
    }
}

/// The estimator's record, as the controller reported it.
struct RemoteRecord {
    errors: Option<EstimateErrors>,
    rejected_frames: u64,
}

impl EstimatorRecord for RemoteRecord {
    fn estimate_errors(&self) -> Option<&EstimateErrors> {
        self.errors.as_ref()
    }

    fn rejected_frames(&self) -> u64 {
        self.rejected_frames
    }
}

/// Runs `scenario`'s plant against the controller at the other end of `reader` (its replies)
/// and `writer` (its input), like [`crate::run`]: validates, opens the log (if any), runs to
/// the distance or the time cap, writes the summary JSON and returns it. Closing `writer` when
/// this returns ends the controller's session (EOF).
pub fn run<R: BufRead, W: Write>(
    scenario: &Scenario,
    reader: R,
    writer: W,
    hooks: &RunHooks,
) -> Result<RunOutput, RunError> {
    scenario.validate()?;
    if !scenario.disturbances.is_nominal() {
        return Err(RunError::DisturbancesNotRemote);
    }
    let summary_path = scenario.summary_path();
    // fail early on an unwritable summary path, before any simulation time is spent
    outfile::check(&summary_path)?;
    crate::closed_loop::check_stances_path(scenario)?;
    let writer_log = match scenario.mcap_path() {
        Some(p) => Some(LogWriter::create_with(
            &p,
            wairlog::LogOptions { live: hooks.live.cloned(), ..Default::default() },
        )?),
        None => None,
    };
    let plant = Plant::with_terrain(scenario.plant_config(), scenario.terrain()?)?;
    let mut recorder = writer_log.map(|w| Recorder::new(w, &plant, scenario.mu));
    if let Some(r) = recorder.as_mut() {
        r.set_config(serde_json::to_string(scenario).unwrap_or_default());
    }
    let mut link = Link { reader, writer, line: String::new(), n: 0 };
    let result = simulate(scenario, plant, &mut link, recorder.as_mut(), hooks);
    conclude(result, recorder, &summary_path)
}

/// The hello exchange: ours out, the controller's back, checked against the plant.
fn handshake<R: BufRead, W: Write>(
    link: &mut Link<R, W>,
    sc: &Scenario,
    plant: &Plant,
) -> Result<(), LinkError> {
    let hello = ClientHello {
        protocol: PROTOCOL_VERSION,
        client: Some(format!("wair {} plant side (Rapier)", env!("CARGO_PKG_VERSION"))),
        dt: Some(plant.dt()),
        initial_q: Some(core::array::from_fn(|i| plant.measurement().q[i / 3][i % 3])),
        diagnostics: true,
    };
    link.send(&protocol::hello_line(&hello))?;
    let line = link.receive("instead of answering the hello")?;
    let theirs = match protocol::decode_controller_hello(line) {
        Ok(h) => h,
        Err(source) => {
            return Err(match serde_json::from_str::<Reply>(line) {
                Ok(Reply { error: Some(error), .. }) => LinkError::Refused { line: 1, error },
                _ => LinkError::Reply { line: 1, source },
            })
        }
    };
    let check = |field, ours: f64, theirs: f64| {
        if ours.to_bits() == theirs.to_bits() {
            Ok(())
        } else {
            Err(LinkError::Mismatch { field, ours, theirs })
        }
    };
    check("dt", plant.dt(), theirs.dt)?;
    check("mpc_rate_hz", sc.mpc_rate_hz, theirs.mpc_rate_hz)?;
    check("startup_hold_s", sc.startup_hold_s, theirs.startup_hold_s)?;
    Ok(())
}

fn simulate<R: BufRead, W: Write>(
    sc: &Scenario,
    mut plant: Plant,
    link: &mut Link<R, W>,
    mut rec: Option<&mut Recorder>,
    hooks: &RunHooks,
) -> Result<(Summary, End), RunError> {
    let wall = Instant::now();
    handshake(link, sc, &plant)?;
    let dt = plant.dt();
    let foot_radius = plant.config().foot_radius;
    let mut sensors = SensorModel::new(sc.sensors, sc.seed)?;
    // Start-up hold: the plant does not step; the controller calibrates on frames at rest.
    let n = (sc.startup_hold_s / dt).round() as i64;
    for k in (1..=n).rev() {
        let frame = sensors.sample(&plant, plant.measurement(), -(k as f64) * dt, 0.0);
        link.exchange(&frame)?;
    }
    let mut record = RemoteRecord {
        errors: Some(EstimateErrors::new(plant.measurement(), plant.slope(), foot_radius)),
        rejected_frames: 0,
    };
    let series_every = ((1.0 / (sc.output.series_hz() * dt)).round() as u64).max(1);
    let scene_every = ((1.0 / (sc.output.scene_hz() * dt)).round() as u64).max(1);
    let mut metrics = crate::closed_loop::metrics_for(sc, &plant);
    let mut stats = TickStats::default();
    let mut init_ms = 0.0;
    let mut steps: u64 = 0;
    let mut last_estimate: Option<EstimateDiag> = None;
    let start = *plant.measurement();
    let rule = EndRule::new(sc, &plant);
    let mut input;
    let end = loop {
        if hooks.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            break End::Interrupted;
        }
        let truth = *plant.measurement();
        let frame = sensors.sample(&plant, &truth, plant.time(), dt);
        let reply = link.exchange(&frame)?;
        if steps == 0 && reply.status == Status::Calibrating {
            return Err(RunError::StartUp {
                reason: "the controller's estimator did not settle during startup_hold_s (calibration and the plane's prior need ≈ 0.5 s)",
            });
        }
        let diag = reply.diag.as_ref().ok_or(LinkError::NoDiagnostics { line: link.n })?;
        if let (Some(e), Some(errors)) = (&diag.estimate, record.errors.as_mut()) {
            errors.update(&e.to_estimate(), &truth, plant.terrain().facets()[truth.segment].angle.abs());
            last_estimate = Some(e.clone());
        }
        if let Some(p) = &diag.plan {
            if p.init {
                init_ms = p.solve_ms;
            } else {
                stats.record_tick(p.solve_ms, p.scp_iterations, &p.status);
            }
        }
        record.rejected_frames = diag.rejected_frames;
        let command = onboard::ActuatorCommand { tau: reply.tau, thrust_body: reply.thrust_body.into() };
        input = PlantInput::from_command(&command, &plant.measurement().rotation);
        let planned_stance = diag.stance;
        plant.step(&input)?;
        steps += 1;
        let meas = plant.measurement();
        metrics.update(meas, plant.applied(), planned_stance);
        if let Some(r) = rec.as_deref_mut() {
            if steps % series_every == 0 {
                r.series(meas, plant.applied())?;
                if let (Some(e), Some(errors)) = (&last_estimate, record.errors.as_ref()) {
                    r.estimate(&crate::recorder::estimate_sample(
                        &errors.last,
                        e.velocity_o,
                        e.height,
                        foot_radius,
                    ))?;
                }
            }
            if steps % scene_every == 0 {
                r.scene(&plant, meas, plant.applied(), None)?;
            }
        }
        if let Some(end) = rule.after_step(&plant, hooks, steps) {
            break end;
        }
    };
    metrics.finish();
    let record = RunRecord {
        scenario: sc,
        plant: &plant,
        metrics: &metrics,
        stats: &mut stats,
        controller: &record,
        climbed_m: rule.climbed(&plant),
        start: &start,
        init_ms,
        wall_s: wall.elapsed().as_secs_f64(),
        end: &end,
        // the controller is in the other process: its answers are not seen from here
        robustness: crate::faults::Robustness {
            true_mass_kg: plant.total_mass(),
            mu_plan_final: sc.mu_plan,
            mu_plan_lowest: sc.mu_plan,
            thrust_max_plan_final: if sc.thrust {
                sc.mpc_settings(&sc.nominal_params()).problem.thrust_max
            } else {
                0.0
            },
            ..Default::default()
        },
    };
    Ok((record.finish()?, end))
}
