//! The controller the closed loop runs, in one of two modes (`Scenario::estimator`):
//!
//! - **`kf`** (default) — Husky's: the sensor model samples the plant ([`sim::SensorModel`]), the
//!   onboard controller estimates its state and slope from those frames alone and turns the
//!   active plan into joint torques and a body-frame thrust ([`onboard::Onboard`]). The plant's
//!   truth feeds the estimation metrics only ([`sim::EstimateErrors`]).
//! - **`truth`** — the comparison ("cheater") mode of earlier revisions: the MPC and the leg
//!   controller get the plant's true state in S (plus the optional white noise of
//!   `[plant.noise]`) and the true slope.
use crate::delayed_mpc::MpcInput;
use crate::scenario::{Estimator, Scenario};
use crate::RunError;
use hrom::{Params, State, N_LEGS};
use onboard::{ActivePlan, LegController, LegMode, Onboard};
use sim::{EstimateErrors, Measurement, Plant, PlantInput, SensorModel};

/// The `kf` controller: sensors, onboard estimator + legs, and the error bookkeeping.
pub(crate) struct KfController {
    pub(crate) onboard: Onboard,
    sensors: SensorModel,
    pub(crate) errors: Option<EstimateErrors>,
    hold_s: f64,
    thrust: bool,
}

/// Where the `truth` mode looks up a swinging foot's landing facet on a terrain: this far ahead
/// of the foot along the planning facet (m; a stride, 0.15 m/s × 0.5 s).
const TRUTH_LANDING_AHEAD_M: f64 = 0.075;

/// The `truth` controller: the onboard leg controller on the true (or noisy) state; in
/// `shadow` mode with the onboard estimator alongside, scored but unused.
pub(crate) struct TruthController {
    legs: LegController,
    m: Measurement,
    shadow: Option<Box<KfController>>,
    /// On a terrain: the segment whose frame the MPC plans in (the one under the COM at the
    /// last MPC tick).
    facet: usize,
}

impl TruthController {
    /// The state in the planning frame and, on a terrain, that frame's slope, the true ground
    /// normal under each foot in it and each foot's own facet where it is not the planning one
    /// (a single slope: the planner keeps its own slope, every normal along z).
    fn estimate(&mut self, plant: &Plant) -> Result<MpcInput, RunError> {
        let terrain = plant.terrain();
        let (slope, normals, grounds) = if terrain.is_single() {
            (None, None, None)
        } else {
            self.facet = terrain.locate(&self.m.position).segment;
            let f = terrain.facets()[self.facet];
            let rt = f.frame().transpose();
            let normals =
                self.m.feet.map(|ft| rt * terrain.facets()[terrain.locate(&ft.position).segment].normal);
            // told the terrain: each foot's own facet where it is not the planning one — under a
            // standing foot, where a swinging one lands (a stride ahead of it)
            let r = plant.config().foot_radius;
            let grounds = self.m.feet.map(|ft| {
                let probe =
                    if ft.contact { ft.position } else { ft.position + f.dir * TRUTH_LANDING_AHEAD_M };
                let j = terrain.locate(&probe).segment;
                (j != self.facet).then(|| {
                    // the plane of the ball centres on facet j, in the planning frame (whose
                    // z = 0 is that of the ball centres on the planning facet)
                    let fj = terrain.facets()[j];
                    (rt * (fj.start + fj.normal * r - f.start) - nalgebra::Vector3::z() * r, rt * fj.normal)
                })
            });
            (Some(f.angle), Some(normals), Some(grounds))
        };
        let mut x = State::zeros();
        plant.truth_estimate(&self.m, self.facet, &mut x)?;
        Ok(MpcInput { x, slope, gravity: None, normals, grounds, mu: None, thrust_max: None })
    }
}

/// One of the two modes.
pub(crate) enum Controller {
    Truth(Box<TruthController>),
    Kf(Box<KfController>),
}

impl Controller {
    pub(crate) fn new(sc: &Scenario, plant: &Plant) -> Result<Self, RunError> {
        // the controller's model is the nominal one: a plant with a model error does not tell it
        let params = &sc.nominal_params();
        let foot_radius = plant.config().foot_radius;
        let kf = || -> Result<Box<KfController>, RunError> {
            let settings = sc.onboard_settings(foot_radius);
            Ok(Box::new(KfController {
                onboard: Onboard::new(settings, params)?,
                sensors: SensorModel::new(sc.sensors, sc.seed)?,
                errors: None,
                hold_s: sc.startup_hold_s,
                thrust: sc.thrust,
            }))
        };
        let truth = |shadow| -> Result<Self, RunError> {
            Ok(Controller::Truth(Box::new(TruthController {
                legs: LegController::new(sc.leg_control, params, foot_radius)?,
                m: *plant.measurement(),
                shadow,
                facet: 0,
            })))
        };
        match sc.estimator {
            Estimator::Truth => truth(None),
            Estimator::Shadow => truth(Some(kf()?)),
            Estimator::Kf => Ok(Controller::Kf(kf()?)),
        }
    }

    /// Before release (t < 0): the state the MPC's initialisation solve starts from, and the
    /// slope to plan on (`None`: the planner keeps its configured slope — the truth mode).
    /// In `kf` mode the robot is held still for `startup_hold_s` while the estimator calibrates
    /// at rest and fits the ground under its feet from the level prior; the plant does not step.
    pub(crate) fn start(&mut self, plant: &mut Plant) -> Result<MpcInput, RunError> {
        match self {
            Controller::Truth(c) => {
                if let Some(k) = c.shadow.as_mut() {
                    k.start(plant)?;
                }
                c.m = plant.sense();
                c.estimate(plant)
            }
            Controller::Kf(c) => c.start(plant),
        }
    }

    /// What the controller learns of the plant at the start of a step.
    pub(crate) fn observe(&mut self, plant: &mut Plant, active: &ActivePlan) -> Result<(), RunError> {
        match self {
            Controller::Truth(c) => {
                if let Some(k) = c.shadow.as_mut() {
                    k.observe(plant, active);
                }
                c.m = plant.sense();
            }
            Controller::Kf(c) => c.observe(plant, active),
        }
        Ok(())
    }

    /// The MPC's input at an MPC tick: the state estimate (HROM, planning frame) and the slope.
    pub(crate) fn estimate(&mut self, plant: &Plant) -> Result<MpcInput, RunError> {
        match self {
            Controller::Truth(c) => c.estimate(plant),
            Controller::Kf(c) => Ok(c.mpc_input()),
        }
    }

    /// The plant's input for this step from the active plan, and the plan's contact flags.
    pub(crate) fn act(
        &mut self,
        plant: &Plant,
        active: &ActivePlan,
        params: &Params,
        thrust: bool,
        input: &mut PlantInput,
    ) -> Result<[bool; N_LEGS], RunError> {
        match self {
            Controller::Truth(c) => {
                let reference = active
                    .reference(plant.time(), params, thrust)
                    .ok_or(RunError::StartUp { reason: "no plan is active" })?;
                if plant.terrain().is_single() {
                    sim::control_on_truth(&c.legs, &c.m, &plant.gravity_s(), &reference, input)?;
                } else {
                    // the plan is in the segment's frame: the legs see the state turned into it,
                    // the thrust is turned back into the plant's
                    let r = plant.terrain().facets()[c.facet].frame();
                    let mut s = c.m.leg_state();
                    s.rotation = r.transpose() * s.rotation;
                    let mut out = onboard::LegOutput::default();
                    c.legs.compute(&s, &(r.transpose() * plant.gravity_s()), &reference, &mut out)?;
                    out.thrust = r * out.thrust;
                    *input = PlantInput::from_output(&out);
                }
                Ok(reference.legs.map(|l| l.mode == LegMode::Stance))
            }
            Controller::Kf(c) => {
                // a rejected frame holds the previous command (counted in the summary)
                let step = c.onboard.act(active);
                *input = PlantInput::from_command(&step.command, &plant.measurement().rotation);
                Ok(c.onboard.reference().legs.map(|l| l.mode == LegMode::Stance))
            }
        }
    }

    /// The propulsion unit reports the share of its thrust still available (`kf` mode: the
    /// onboard controller hears it; `truth` mode has no answers).
    pub(crate) fn report_thrust_capacity(&mut self, capacity: f64) {
        if let Controller::Kf(c) = self {
            c.onboard.report_thrust_capacity(capacity);
        }
    }

    /// The onboard estimator's parts, if one runs (`kf`, or alongside in `shadow`).
    pub(crate) fn kf(&self) -> Option<&KfController> {
        match self {
            Controller::Kf(c) => Some(c),
            Controller::Truth(c) => c.shadow.as_deref(),
        }
    }
}

impl Controller {
    /// Estimate against truth for the log's `/estimate` topic, when an estimator runs: the last
    /// scored step, heights above the ground (the foot balls' radius added back).
    pub(crate) fn estimate_sample(&self, foot_radius: f64) -> Option<wairlog::EstimateSample> {
        let k = self.kf()?;
        let s = k.errors.as_ref()?.last;
        let e = k.onboard.estimate();
        Some(crate::recorder::estimate_sample(&s, e.velocity_o.into(), e.height, foot_radius))
    }
}

impl KfController {
    /// The estimate, the estimated slope and the feet's ground normals for the MPC.
    fn mpc_input(&self) -> MpcInput {
        MpcInput::from_onboard(&self.onboard, self.thrust)
    }

    /// The robot held still for `hold_s` while the estimator calibrates and settles (module docs
    /// of [`Controller::start`]).
    fn start(&mut self, plant: &mut Plant) -> Result<MpcInput, RunError> {
        let dt = plant.dt();
        let n = (self.hold_s / dt).round() as i64;
        let none = ActivePlan::default();
        for k in (1..=n).rev() {
            let frame = self.sensors.sample(plant, plant.measurement(), -(k as f64) * dt, 0.0);
            // a rejected frame is counted (summary) and the next one used
            let _ = self.onboard.observe(&frame, &none);
        }
        let e = self.onboard.estimate();
        if !e.ready {
            return Err(RunError::StartUp {
                reason: "the estimator did not settle during startup_hold_s (calibration and the plane's prior need ≈ 0.5 s)",
            });
        }
        self.errors =
            Some(EstimateErrors::new(plant.measurement(), plant.slope(), plant.config().foot_radius));
        Ok(self.mpc_input())
    }

    /// One sensor frame of the plant's current state through the estimator, scored.
    fn observe(&mut self, plant: &Plant, active: &ActivePlan) {
        let truth = *plant.measurement();
        let frame = self.sensors.sample(plant, &truth, plant.time(), plant.dt());
        // a rejected frame is counted by the onboard controller and holds its command
        if self.onboard.observe(&frame, active).is_ok() {
            if let Some(err) = self.errors.as_mut() {
                let slope = plant.terrain().facets()[truth.segment].angle.abs();
                err.update(self.onboard.estimate(), &truth, slope);
            }
        }
    }
}
