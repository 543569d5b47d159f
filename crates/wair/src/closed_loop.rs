//! The closed loop (DESIGN §6): plant and leg control at the physics rate, MPC at `mpc_rate_hz`,
//! the plan computed at MPC tick k applied from tick k+1 (computational delay, default on), the
//! state estimate projected from the plant's sensing.
//!
//! Start-up: before time starts, the planner solves once from the initial (standing) state —
//! the controller's initialisation, as on the robot before it is released; that plan is active
//! from t = 0. From then on every plan pays the delay.
use crate::recorder::Recorder;
use crate::scenario::Scenario;
use crate::summary::{quantile, Summary};
use crate::RunError;
use colloc::{Mpc, Plan, PlanSample, ScpStatus};
use hrom::Model;
use sim::{LegController, Metrics, PlanReference, Plant, PlantInput};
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
    /// Live view (issue 14): the log also goes to this Foxglove WebSocket server, paced to its rate.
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

/// Cone use from which a contact counts as at the friction limit (sliding or about to).
pub const CONE_LIMIT: f64 = 0.999;

/// What the MPC worker thread hands back: the planner, the tick time (s) and its plan.
type WorkerResult = (Mpc, f64, Result<Plan, colloc::CollocError>);

/// Statistics of the MPC ticks of a run (the initialisation solve excluded).
#[derive(Default)]
struct TickStats {
    mpc_ms: Vec<f64>,
    scp_iters: u64,
    qp_failures: u64,
    statuses: std::collections::BTreeMap<String, u64>,
}

impl TickStats {
    fn record(&mut self, plan: &Plan) {
        let r = &plan.report;
        self.mpc_ms.push(r.solve_time_s * 1e3);
        self.scp_iters += r.scp_iterations as u64;
        if r.status == ScpStatus::QpFailed {
            self.qp_failures += 1;
        }
        *self.statuses.entry(r.status.as_str().to_string()).or_default() += 1;
    }
}

/// How a run ended.
enum End {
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
    check_writable(&summary_path)?;
    let writer = match scenario.mcap_path() {
        // Live view (issue 14): the writer logs into the server's context and paces itself.
        Some(p) => Some(LogWriter::create_with(
            &p,
            wairlog::LogOptions { live: hooks.live.cloned(), ..Default::default() },
        )?),
        None => None,
    };
    let plant = Plant::new(scenario.plant_config())?;
    let mut recorder = writer.map(|w| Recorder::new(w, &plant, scenario.mu));
    if let Some(r) = recorder.as_mut() {
        r.set_config(serde_json::to_string(scenario).unwrap_or_default());
    }
    let result = simulate(scenario, plant, recorder.as_mut(), hooks);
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
    write_summary(&summary_path, &summary)?;
    Ok(RunOutput { summary, log })
}

fn check_writable(path: &std::path::Path) -> Result<(), RunError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() {
        return Err(RunError::Summary {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "directory does not exist"),
        });
    }
    Ok(())
}

/// Writes the summary atomically (temporary file + rename).
pub fn write_summary(path: &std::path::Path, s: &Summary) -> Result<(), RunError> {
    let err = |source| RunError::Summary { path: path.to_path_buf(), source };
    let tmp = path.with_extension("json.partial");
    let text = serde_json::to_string_pretty(s).map_err(|e| err(std::io::Error::other(e)))?;
    std::fs::write(&tmp, text + "\n").map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}

/// The state estimate for the planner: the measurement projected to HROM, with the feet's ball
/// centres (the HROM foot points, `foot_radius` above the slope when standing) moved onto the
/// planner's ground plane z = 0 by shifting the COM height.
fn estimate(m: &sim::Measurement, plant: &Plant, x: &mut hrom::State) -> Result<(), RunError> {
    m.hrom_state(plant.geometry(), x)?;
    x[hrom::layout::P_B + 2] -= plant.config().foot_radius;
    Ok(())
}

fn simulate(
    sc: &Scenario,
    mut plant: Plant,
    mut rec: Option<&mut Recorder>,
    hooks: &RunHooks,
) -> Result<(Summary, End), RunError> {
    let wall = Instant::now();
    let params = *plant.params();
    let model = Model::new(params, plant.slope())?;
    let legs = LegController::for_plant(sc.leg_control, &plant)?;
    let mut mpc = Mpc::new(model, sc.mpc_settings(&params))?;
    let dt = plant.dt();
    let steps_per_mpc = sc.steps_per_mpc();
    let series_every = ((1.0 / (sc.output.series_hz() * dt)).round() as u64).max(1);
    let scene_every = ((1.0 / (sc.output.scene_hz() * dt)).round() as u64).max(1);
    let weight = plant.total_mass() * params.gravity;
    let mut metrics = Metrics::new(sc.mu, 3);
    let mut cone_samples: Vec<f64> = Vec::with_capacity(1 << 16);
    let mut stats = TickStats::default();
    let mut thrust_sum = 0.0;
    // Loaded contacts at the friction limit (cone use ≥ CONE_LIMIT), by planned phase [swing, stance].
    let mut at_limit = [0u64; 2];
    let mut steps: u64 = 0;

    let mut x = hrom::State::zeros();
    estimate(&plant.sense(), &plant, &mut x)?;
    let x_start = hrom::layout::position(&x);
    // Initialisation solve (before t = 0, see the module docs); not counted in the tick latency.
    let init = mpc.tick(0.0, &x)?.clone();
    let init_ms = init.report.solve_time_s * 1e3;
    if let Some(r) = rec.as_deref_mut() {
        r.mpc(0.0, &init)?;
    }
    let mut active = init;
    let mut sample = PlanSample::default();
    let mut input = PlantInput::default();
    let g_s = plant.gravity_s();
    let cos_tilt_max = sc.fall_tilt_deg.to_radians().cos();
    // With the delay modelled, the solve started at tick k runs on a second thread while the plant
    // simulates the period up to tick k+1, where its plan is collected and activated. The plan
    // does not depend on the thread's timing, so results stay bit-identical.
    let mut mpc_slot = Some(mpc);
    let end = std::thread::scope(|scope| -> Result<End, RunError> {
        let mut worker: Option<std::thread::ScopedJoinHandle<'_, WorkerResult>> = None;
        let end = loop {
            let t = plant.time();
            if hooks.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                break End::Interrupted;
            }
            let m = plant.sense();
            if steps > 0 && steps % steps_per_mpc as u64 == 0 {
                estimate(&m, &plant, &mut x)?;
                if let Some(h) = worker.take() {
                    let (back, t_tick, plan) =
                        h.join().map_err(|_| RunError::Internal("MPC worker panicked".into()))?;
                    mpc_slot = Some(back);
                    let plan = plan?;
                    stats.record(&plan);
                    if let Some(r) = rec.as_deref_mut() {
                        r.mpc(t_tick, &plan)?;
                    }
                    active = plan;
                }
                let mut mpc = mpc_slot.take().ok_or_else(|| RunError::Internal("MPC missing".into()))?;
                if sc.delay {
                    let xe = x;
                    worker = Some(scope.spawn(move || {
                        let plan = mpc.tick(t, &xe).cloned();
                        (mpc, t, plan)
                    }));
                } else {
                    let plan = mpc.tick(t, &x)?.clone();
                    mpc_slot = Some(mpc);
                    stats.record(&plan);
                    if let Some(r) = rec.as_deref_mut() {
                        r.mpc(t, &plan)?;
                    }
                    active = plan;
                }
            }
            active.sample(t, &mut sample);
            clamp_to_joint_box(&mut sample.x, &params);
            let mut reference = PlanReference::from_hrom(&sample.x, &sample.u, sample.stance);
            if !sc.thrust {
                reference.thrust = nalgebra::Vector3::zeros();
            }
            legs.compute(&m, &g_s, &reference, &mut input)?;
            plant.step(&input)?;
            steps += 1;
            let meas = plant.measurement();
            metrics.update(meas, plant.applied());
            for (leg, f) in meas.feet.iter().enumerate() {
                if f.contact {
                    if let Some(c) = sim::cone_use(&f.force, sc.mu) {
                        cone_samples.push(c);
                        if c >= CONE_LIMIT {
                            at_limit[usize::from(sample.stance[leg])] += 1;
                        }
                    }
                }
            }
            thrust_sum += plant.applied().thrust.norm();
            if let Some(r) = rec.as_deref_mut() {
                if steps % series_every == 0 {
                    r.series(meas, plant.applied())?;
                }
                if steps % scene_every == 0 {
                    r.scene(&plant, meas, plant.applied(), Some(&active))?;
                }
            }
            let climbed = meas.position.x - x_start.x;
            if let Some(p) = hooks.progress {
                if steps % 100 == 0 {
                    p(plant.time(), climbed);
                }
            }
            // Falls and ends.
            let up = meas.rotation[(2, 2)];
            if meas.torso_contact {
                break End::Fell("torso touched the slope".into());
            }
            if up < cos_tilt_max {
                break End::Fell(format!(
                    "torso tilted {:.0}° from the slope normal",
                    up.clamp(-1.0, 1.0).acos().to_degrees()
                ));
            }
            if climbed < -sc.fall_slide_m {
                break End::Fell(format!("slid {:.2} m down the slope", -climbed));
            }
            if climbed >= sc.distance_m {
                break End::Completed;
            }
            if plant.time() >= sc.duration_s - 0.5 * dt {
                break End::TimeCap;
            }
        };
        // A solve still in flight when the run ends is joined and dropped.
        if let Some(h) = worker.take() {
            let _ = h.join();
        }
        Ok(end)
    })?;
    metrics.finish();
    let sim_time = plant.time();
    let wall_s = wall.elapsed().as_secs_f64();
    let climbed = plant.measurement().position.x - x_start.x;
    let n_ticks = stats.mpc_ms.len().max(1) as f64;
    let mean_thrust = if steps > 0 { thrust_sum / steps as f64 } else { 0.0 };
    let max_cone = cone_samples.iter().copied().fold(0.0, f64::max);
    let summary = Summary {
        slope_deg: sc.slope_deg,
        climbed_m: climbed,
        mean_speed_mps: if sim_time > 0.0 { climbed / sim_time } else { 0.0 },
        fell: matches!(end, End::Fell(_)),
        fall_reason: match &end {
            End::Fell(r) => r.clone(),
            End::TimeCap => format!("time cap {} s reached before {} m", sc.duration_s, sc.distance_m),
            End::Interrupted => "interrupted".into(),
            End::Completed => String::new(),
        },
        max_cone_use: max_cone,
        cone_limit_fraction: (at_limit[0] + at_limit[1]) as f64 / cone_samples.len().max(1) as f64,
        cone_limit_in_planned_swing: at_limit[0],
        p99_cone_use: quantile(&mut cone_samples, 0.99),
        max_slip_m: metrics.max_slip(),
        mean_thrust_n: mean_thrust,
        peak_thrust_n: metrics.peak_thrust,
        thrust_share: mean_thrust / weight,
        peak_joint_torque_nm: metrics.peak_torque_overall(),
        mpc_ms_p50: quantile(&mut stats.mpc_ms, 0.5),
        mpc_ms_p99: quantile(&mut stats.mpc_ms, 0.99),
        mpc_ms_max: stats.mpc_ms.iter().copied().fold(0.0, f64::max),
        mpc_init_ms: init_ms,
        mpc_ticks: stats.mpc_ms.len() as u64,
        scp_iterations_mean: stats.scp_iters as f64 / n_ticks,
        qp_failures: stats.qp_failures,
        sim_time_s: sim_time,
        wall_time_s: wall_s,
        real_time_factor: if wall_s > 0.0 { sim_time / wall_s } else { 0.0 },
        seed: sc.seed,
        thrust: sc.thrust,
        mu: sc.mu,
        mu_plan: sc.mu_plan,
        lean: sc.lean,
        reference_height_m: sc.mpc.problem.reference.height,
        gait: sc.gait.name().into(),
        mpc_formulation: match sc.mpc.problem.formulation {
            colloc::Formulation::Torso => "torso",
            colloc::Formulation::Full => "full",
        }
        .into(),
        reached_distance: matches!(end, End::Completed),
        end: match &end {
            End::Completed => "completed",
            End::TimeCap => "time_cap",
            End::Fell(_) => "fell",
            End::Interrupted => "interrupted",
        }
        .into(),
        peak_cone_use_per_leg: metrics.peak_cone_use,
        peak_torque_per_leg_nm: metrics.peak_torque.map(|t| t.amax()),
        stances: metrics.stances.len(),
        mpc_status_counts: stats.statuses,
    };
    Ok((summary, end))
}

/// Clamps the planned leg coordinates to HROM's joint box and the leg length to what thigh and
/// shin reach (the box may be configured wider). Knots respect the box; the cubic Hermite
/// interpolation between them can overshoot (measured: a thrust-less 50° crawl asked for a leg
/// length beyond the thigh + shin reach and aborted the run with an error instead of ending in
/// its slide).
fn clamp_to_joint_box(x: &mut hrom::State, p: &hrom::Params) {
    let lim = &p.limits;
    let lo = lim.r[0].max((p.thigh_length - p.shin_length).abs() + 1e-6);
    // never an empty interval (clamp would panic): a box wholly beyond reach clamps to its end
    let hi = lim.r[1].min(p.thigh_length + p.shin_length - 1e-6).max(lo);
    for leg in 0..hrom::N_LEGS {
        let q = hrom::layout::leg_q(x, leg);
        let c = nalgebra::Vector3::new(
            q.x.clamp(lim.phi[0], lim.phi[1]),
            q.y.clamp(lim.gamma[0], lim.gamma[1]),
            q.z.clamp(lo, hi),
        );
        hrom::layout::set_leg_q(x, leg, &c);
    }
}
