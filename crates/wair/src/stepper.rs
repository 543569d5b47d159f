//! The controller's sequencing at the physics rate — one piece that the in-process closed loop
//! ([`crate::closed_loop`]) and the process boundary (`wair-cli control`, [`crate::control`])
//! both run, so that one sensor stream gives one command stream whichever side of a pipe the
//! plant is on.
//!
//! Per physics step, between the onboard controller's `observe` (the frame → the estimate) and
//! its `act` (the active plan → the command), [`Stepper::step`] does the MPC's part: at an MPC
//! tick it collects the solve in flight, activates its plan into the onboard's fixed buffers
//! ([`ActivePlan`]) and submits a new solve from the estimate. Before the first step,
//! [`Stepper::start`] runs the planner's initialisation solve (to convergence) and activates it.
//!
//! MPC ticks fall on sensor time: tick n at `t₀ + n · T` (T = `steps_per_mpc · dt`, t₀ the start
//! time), taken by the first frame with `t ≥ t₀ + n T − dt/2`. With one frame per physics step
//! that is every `steps_per_mpc`-th frame, as the closed loop has always counted.
//!
//! [`Timing`] says when a plan applies: [`Timing::Lockstep`] (the closed loop's delay model: the
//! plan computed at tick k is activated at tick k+1, one MPC period later in sensor time, on any
//! machine), [`Timing::Immediate`] (no delay: solved and activated within the tick) or
//! [`Timing::Realtime`] (a robot: activated at the first step after the solve finishes; a tick
//! whose predecessor is still solving is skipped and counted). A faulty MPC computer
//! ([`sim::TimingFault`]: extra delay, jitter, dropped ticks; `Stepper::with_plan_timing`)
//! holds collected plans back or loses them on top of that.
use crate::delayed_mpc::{copy_plan, DelayedMpc, MpcInput};
use crate::faults::PlanTiming;
use crate::scenario::Scenario;
use crate::summary::TickStats;
use crate::RunError;
use colloc::{Mpc, Plan, PlanReport};
use hrom::{Model, Params};
use onboard::{ActivePlan, ContactSchedule, Knots};

/// When a plan computed at an MPC tick reaches the legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// One MPC period later in sensor time (the plan of tick k is activated at tick k+1):
    /// deterministic, the closed loop's default (`delay = true`).
    Lockstep,
    /// In the tick it is computed (`delay = false`): deterministic, no computational delay.
    Immediate,
    /// As soon as the solve has finished (polled every step): what a robot does; the result
    /// depends on the machine's speed.
    Realtime,
}

impl Timing {
    /// The scenario's model: [`Timing::Lockstep`] with `delay`, [`Timing::Immediate`] without.
    pub fn of(sc: &Scenario) -> Self {
        if sc.delay {
            Timing::Lockstep
        } else {
            Timing::Immediate
        }
    }
}

/// The MPC worker, the active plan and the tick schedule of one run.
pub struct Stepper {
    mpc: DelayedMpc,
    active: ActivePlan,
    plan: Plan,
    schedule: ContactSchedule,
    fallback_slope: f64,
    timing: Timing,
    period: f64,
    half_dt: f64,
    t0: f64,
    next_tick: u64,
    stats: TickStats,
    init_ms: f64,
    skipped: u64,
    faults: Option<PlanTiming>,
    steps: u64,
}

impl Stepper {
    /// The planner of `sc` for a robot with parameters `params`, planning on `planning_slope`
    /// (rad) whenever the estimate brings no slope (the `truth` mode), moved onto its worker
    /// thread; ticks every `sc.steps_per_mpc()` physics steps of `sc.plant.dt`.
    pub fn new(
        sc: &Scenario,
        params: &Params,
        planning_slope: f64,
        timing: Timing,
    ) -> Result<Self, RunError> {
        let model = Model::new(*params, planning_slope)?;
        let settings = sc.mpc_settings(params);
        let g = settings.problem.gait;
        let schedule = ContactSchedule { period: g.period, duty: g.duty, phase_offset: g.phase_offset };
        let mpc = Mpc::new(model, settings)?;
        let plan = mpc.plan().clone();
        let dt = sc.plant_config().dt;
        Ok(Self {
            mpc: DelayedMpc::spawn(mpc),
            active: ActivePlan::default(),
            plan,
            schedule,
            fallback_slope: planning_slope,
            timing,
            period: sc.steps_per_mpc() as f64 * dt,
            half_dt: 0.5 * dt,
            t0: 0.0,
            next_tick: 1,
            stats: TickStats::default(),
            init_ms: 0.0,
            skipped: 0,
            faults: None,
            steps: 0,
        })
    }

    /// The MPC computer's timing faults of the simulated world: each collected plan passes
    /// through `timing` ([`PlanTiming::arrive`]) and reaches the legs when it is due.
    pub(crate) fn with_plan_timing(mut self, timing: PlanTiming) -> Self {
        self.faults = Some(timing);
        self
    }

    /// The timing faults, if any ([`Self::with_plan_timing`]).
    pub(crate) fn plan_timing(&self) -> Option<&PlanTiming> {
        self.faults.as_ref()
    }

    /// The initialisation solve at time `t` (s) from `input` (the estimate and, if known, the
    /// slope to plan on — `None`: the planning slope — and the ground under the feet), to
    /// convergence, waited for; its plan is active from `t` on, and MPC ticks follow at
    /// `t + n T`. Not counted in the tick statistics.
    pub fn start(&mut self, t: f64, input: &MpcInput) -> Result<(), RunError> {
        self.mpc.solve(t, input)?;
        self.activate(input.slope, false)?;
        self.init_ms = self.plan.report.solve_time_s * 1e3;
        self.t0 = t;
        self.next_tick = 1;
        Ok(())
    }

    /// The MPC's part of the step at sensor time `t` (s), between the controller's observe and
    /// act. `estimate` gives the MPC's input (state estimate and slope); it is called only when
    /// needed (at a tick, or when a plan arrives in [`Timing::Realtime`]). Returns the tick time
    /// of the plan activated in this step, if one was ([`Self::plan`] holds it).
    pub fn step<F>(&mut self, t: f64, estimate: F) -> Result<Option<f64>, RunError>
    where
        F: FnOnce() -> Result<MpcInput, RunError>,
    {
        let tick = t >= self.t0 + self.next_tick as f64 * self.period - self.half_dt;
        if tick {
            self.next_tick += 1;
        }
        let now = self.steps;
        self.steps += 1;
        let mut activated = self.mpc_step(t, tick, now, estimate)?;
        if let Some(pt) = self.faults.as_mut() {
            if let Some((plan, slope, t_tick)) = pt.due(now) {
                copy_plan(&mut self.plan, plan);
                self.load(slope)?;
                activated = Some(t_tick);
            }
        }
        Ok(activated)
    }

    /// [`Self::step`] without the timing faults' queue: `now` is the step's index.
    fn mpc_step<F>(&mut self, t: f64, tick: bool, now: u64, estimate: F) -> Result<Option<f64>, RunError>
    where
        F: FnOnce() -> Result<MpcInput, RunError>,
    {
        match self.timing {
            Timing::Lockstep if tick => {
                let input = estimate()?;
                let activated = match self.mpc.collect()? {
                    Some(t_tick) => self.arrive(input.slope, now, t_tick)?,
                    None => None,
                };
                self.mpc.submit(t, &input)?;
                Ok(activated)
            }
            Timing::Immediate if tick => {
                let input = estimate()?;
                self.mpc.solve(t, &input)?;
                self.arrive(input.slope, now, t)
            }
            Timing::Realtime => {
                let mut input = None;
                let mut estimate = Some(estimate);
                let mut get = || -> Result<MpcInput, RunError> {
                    if let Some(f) = estimate.take() {
                        input = Some(f()?);
                    }
                    input.ok_or_else(|| RunError::Internal("estimate taken twice".into()))
                };
                let mut activated = None;
                if let Some(t_tick) = self.mpc.try_collect()? {
                    let slope = get()?.slope;
                    activated = self.arrive(slope, now, t_tick)?;
                }
                if tick {
                    if self.mpc.pending() {
                        self.skipped += 1;
                    } else {
                        let input = get()?;
                        self.mpc.submit(t, &input)?;
                    }
                }
                Ok(activated)
            }
            _ => Ok(None),
        }
    }

    /// Copies the plan in the worker's slot into the active plan (and its copy for logs),
    /// planned on `slope` (the planning slope if `None`).
    fn activate(&mut self, slope: Option<f64>, count: bool) -> Result<(), RunError> {
        {
            let plan = self.mpc.plan();
            if count {
                self.stats.record(&plan);
            }
            copy_plan(&mut self.plan, &plan);
        }
        self.load(slope.unwrap_or(self.fallback_slope))
    }

    /// A plan collected at step `now` from the tick at `t_tick` (s): counted, then activated
    /// unless the timing faults hold it back or lose it. Returns `t_tick` if activated.
    fn arrive(&mut self, slope: Option<f64>, now: u64, t_tick: f64) -> Result<Option<f64>, RunError> {
        let slope = slope.unwrap_or(self.fallback_slope);
        if let Some(pt) = self.faults.as_mut() {
            let plan = self.mpc.plan();
            self.stats.record(&plan);
            if !pt.arrive(&plan, slope, now, t_tick) {
                return Ok(None);
            }
            copy_plan(&mut self.plan, &plan);
            drop(plan);
            self.load(slope)?;
        } else {
            self.activate(Some(slope), true)?;
        }
        Ok(Some(t_tick))
    }

    /// Loads [`Self::plan`] into the active plan, planned on `slope` (rad).
    fn load(&mut self, slope: f64) -> Result<(), RunError> {
        let p = &self.plan;
        let knots = Knots { t: &p.t, x: &p.x, xdot: &p.xdot, u: &p.u, stance: &p.stance };
        self.active.load(&knots, self.schedule, slope)?;
        Ok(())
    }

    /// The plan the legs follow, in the onboard's fixed buffers.
    pub fn active(&self) -> &ActivePlan {
        &self.active
    }

    /// The active plan as the planner wrote it (for logs).
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The solver report of the active plan.
    pub fn report(&self) -> &PlanReport {
        &self.plan.report
    }

    /// The initialisation solve's wall time (ms).
    pub fn init_ms(&self) -> f64 {
        self.init_ms
    }

    /// The timing in use.
    pub fn timing(&self) -> Timing {
        self.timing
    }

    /// MPC ticks skipped because the previous solve was still running ([`Timing::Realtime`]).
    pub fn skipped_ticks(&self) -> u64 {
        self.skipped
    }

    /// Stops the worker (a solve still in flight is joined and dropped) and hands over the tick
    /// statistics and the initialisation solve time (ms).
    pub(crate) fn finish(self) -> (TickStats, f64) {
        let Self { mpc, stats, init_ms, .. } = self;
        drop(mpc);
        (stats, init_ms)
    }
}
