//! The MPC on its own thread — the companion computer of the robot. The closed loop hands it an
//! estimate at each MPC tick and collects the plan one period later (the computational delay,
//! DESIGN §6), or at once without the delay. The worker owns the [`Mpc`]; the plan comes back
//! through one preallocated slot that is copied into, not cloned, so a tick allocates no plan.
//! The plan does not depend on the thread's timing: results are bit-identical to a sequential
//! run.
use crate::RunError;
use colloc::{CollocError, Mpc, Plan};
use hrom::State;
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

/// What a solve starts from: the estimate `x` (planning frame), and — if the controller knows
/// them — the slope to plan on (rad) and the ground normal under each foot (planning frame).
#[derive(Debug, Clone, Copy)]
pub struct MpcInput {
    /// HROM state estimate.
    pub x: State,
    /// Slope of the planning frame (rad); `None`: the planner keeps its own.
    pub slope: Option<f64>,
    /// Gravity in the planning frame (m/s², the full vector); taken instead of `slope` when the
    /// MPC plans with it (`[mpc.problem] lateral_gravity`); `None`: `slope` alone.
    pub gravity: Option<nalgebra::Vector3<f64>>,
    /// Ground normal under each foot; `None`: keep the last (z at first).
    pub normals: Option<[nalgebra::Vector3<f64>; hrom::N_LEGS]>,
    /// Each foot's own ground (point, normal) where it is not the plane; `None`: keep the last.
    pub grounds: Option<[colloc::FootGround; hrom::N_LEGS]>,
    /// μ_plan to plan with (the controller's friction adaptation); `None`: keep the last.
    pub mu: Option<f64>,
    /// T_max to plan with (a thrust fault the controller knows of); `None`: keep the last.
    pub thrust_max: Option<f64>,
}

impl MpcInput {
    /// The onboard estimator's output as the MPC's input: the estimate, the estimated slope and
    /// the ground under each foot.
    pub fn from_estimate(e: &onboard::Estimate) -> Self {
        Self {
            x: e.x,
            slope: Some(e.slope),
            gravity: Some(e.gravity),
            normals: Some(e.foot_normals),
            grounds: Some(e.foot_grounds),
            mu: None,
            thrust_max: None,
        }
    }

    /// The onboard controller's input for the MPC: [`Self::from_estimate`] plus the controller's
    /// answers ([`onboard::adapt`]): the adapted μ_plan and, with thrusters (`thrust`), the
    /// planner's T_max.
    pub fn from_onboard(o: &onboard::Onboard, thrust: bool) -> Self {
        Self {
            mu: Some(o.planner_mu()),
            thrust_max: thrust.then(|| o.planner_thrust_max()),
            ..Self::from_estimate(o.estimate())
        }
    }
}

/// One request: plan from `input` at time `t` (s).
struct Job {
    t: f64,
    input: MpcInput,
}

/// The worker's answer: the tick time and whether the plan in the slot is new.
type Done = (f64, Result<(), CollocError>);

/// Copies `src` into `dst` field by field, reusing `dst`'s buffers (no allocation once the two
/// have the same number of knots).
pub fn copy_plan(dst: &mut Plan, src: &Plan) {
    dst.t.clone_from(&src.t);
    dst.x.clone_from(&src.x);
    dst.u.clone_from(&src.u);
    dst.xdot.clone_from(&src.xdot);
    dst.stance.clone_from(&src.stance);
    dst.force_ok.clone_from(&src.force_ok);
    dst.foot_target.clone_from(&src.foot_target);
    dst.report = src.report;
}

/// The MPC worker thread and its plan slot.
pub struct DelayedMpc {
    jobs: Option<Sender<Job>>,
    done: Receiver<Done>,
    slot: Arc<Mutex<Plan>>,
    worker: Option<JoinHandle<()>>,
    pending: bool,
}

impl DelayedMpc {
    /// Moves `mpc` onto a new thread. `knots` sizes the slot (the MPC's horizon).
    pub fn spawn(mut mpc: Mpc) -> Self {
        let slot = Arc::new(Mutex::new(mpc.plan().clone()));
        let (jobs, rx) = channel::<Job>();
        let (tx, done) = channel::<Done>();
        let out = slot.clone();
        let worker = std::thread::spawn(move || {
            for job in rx {
                let result = (|| {
                    match (job.input.gravity, job.input.slope) {
                        (Some(g), _) if mpc.settings().problem.lateral_gravity => mpc.set_gravity(&g)?,
                        (_, Some(s)) => mpc.set_slope(s)?,
                        _ => {}
                    }
                    if let Some(n) = &job.input.normals {
                        mpc.set_foot_normals(n)?;
                    }
                    if let Some(g) = &job.input.grounds {
                        mpc.set_foot_grounds(g)?;
                    }
                    if let Some(mu) = job.input.mu {
                        mpc.set_mu(mu)?;
                    }
                    if let Some(t) = job.input.thrust_max {
                        mpc.set_thrust_max(t)?;
                    }
                    let plan = mpc.tick(job.t, &job.input.x)?;
                    let mut slot = out.lock().unwrap_or_else(|p| p.into_inner());
                    copy_plan(&mut slot, plan);
                    Ok(())
                })();
                if tx.send((job.t, result)).is_err() {
                    break;
                }
            }
        });
        Self { jobs: Some(jobs), done, slot, worker: Some(worker), pending: false }
    }

    /// Starts a solve from `input` at `t`. One at a time: a solve still in flight must be
    /// collected with [`Self::collect`] first.
    pub fn submit(&mut self, t: f64, input: &MpcInput) -> Result<(), RunError> {
        if self.pending {
            return Err(RunError::MpcWorker {
                what: "a solve was submitted before the previous one was collected",
            });
        }
        let jobs = self.jobs.as_ref().ok_or(RunError::MpcWorker { what: "the MPC worker has stopped" })?;
        jobs.send(Job { t, input: *input })
            .map_err(|_| RunError::MpcWorker { what: "the MPC worker has stopped" })?;
        self.pending = true;
        Ok(())
    }

    /// Waits for the solve in flight: `Ok(Some(t))` with the tick time once its plan is in the
    /// slot ([`Self::plan`]), `Ok(None)` if nothing was in flight; a planner error (non-finite
    /// estimate, bad slope) as `Err`.
    pub fn collect(&mut self) -> Result<Option<f64>, RunError> {
        if !self.pending {
            return Ok(None);
        }
        self.pending = false;
        let (t, r) = self.done.recv().map_err(|_| RunError::MpcWorker { what: "the MPC worker panicked" })?;
        r?;
        Ok(Some(t))
    }

    /// Whether a solve is in flight (submitted, not yet collected).
    pub fn pending(&self) -> bool {
        self.pending
    }

    /// Like [`Self::collect`] without waiting: `Ok(Some(t))` if the solve in flight has finished
    /// (its plan is in the slot), `Ok(None)` if it is still running or nothing was in flight.
    pub fn try_collect(&mut self) -> Result<Option<f64>, RunError> {
        if !self.pending {
            return Ok(None);
        }
        match self.done.try_recv() {
            Ok((t, r)) => {
                self.pending = false;
                r?;
                Ok(Some(t))
            }
            Err(std::sync::mpsc::TryRecvError::Empty) => Ok(None),
            Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                self.pending = false;
                Err(RunError::MpcWorker { what: "the MPC worker panicked" })
            }
        }
    }

    /// Solves at once (no delay): submit and collect.
    pub fn solve(&mut self, t: f64, input: &MpcInput) -> Result<(), RunError> {
        self.submit(t, input)?;
        self.collect().map(|_| ())
    }

    /// The latest plan.
    pub fn plan(&self) -> MutexGuard<'_, Plan> {
        self.slot.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Drop for DelayedMpc {
    /// A solve still in flight finishes and is dropped; the worker stops.
    fn drop(&mut self) {
        self.jobs = None;
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
    }
}
