//! # onboard — what runs on Husky every millisecond
//!
//! The controller's half that lives on the robot's flight controller (a Pixhawk, STM32 Cortex-M,
//! `thumbv7em-none-eabihf`): state and slope estimation from the torso IMU and the joint
//! encoders, and the 1 kHz leg controller that turns the MPC's plan into joint torques and a
//! thrust command. It knows only what the sensors say (DESIGN §8): no position, velocity, slope,
//! contact force or contact flag reaches it.
//!
//! `#![no_std]` without `alloc`: every buffer is sized at construction ([`Onboard::new`]), a
//! step allocates nothing (a counting allocator proves it in `tests/alloc.rs`). It must not plan
//! (plans come from `colloc` on the companion computer, copied into an [`ActivePlan`]) and must
//! not know the simulator.
//!
//! ## Pieces
//! | module | does | paper / literature |
//! |---|---|---|
//! | [`frame`] | sensor frame in, actuator command out, range checks | DESIGN §8 |
//! | [`joints`] | joint rates from 14-bit encoders (α–β tracker) | |
//! | [`attitude`] | roll/pitch w.r.t. gravity, integrated yaw, gyro bias: velocity-aided | Mahony 2008, velocity-aided AHRS |
//! | [`kf`] | body position/velocity in O, four feet: linear KF, stance trust, gating | MIT Cheetah (Bledt 2018) |
//! | [`plane`] | ground plane through the stance footholds, θ̂, the slope frame Ŝ | |
//! | [`footholds`] | each foot's own ground from all feet's footholds (terrains) | |
//! | [`estimator`] | the above in one step → [`Estimate`] (HROM state in Ŝ for the MPC) | |
//! | [`plan`] | the active plan in fixed buffers, sampled with the planner's interpolant | paper Eq. 13 |
//! | [`leg_control`] | stance GRF → torques through `J_cᵀ` + PD, swing foot PD, clamps | DESIGN §6 |
//! | [`adapt`] | slip detection → online μ_plan; a reported thrust fault → the planner's T_max | |
//!
//! Frames: **O** odometry (gravity-aligned, z up, origin and yaw fixed at start-up), **Ŝ** the
//! estimated slope frame (z along the ground normal, x up its steepest line), **b** body.
//!
//! ## One firmware tick
//! ```
//! use onboard::{ActivePlan, Onboard, OnboardSettings, SensorFrame};
//! let params = hrom::Params::husky();
//! let mut robot = Onboard::new(OnboardSettings::default(), &params)?;
//! let plan = ActivePlan::default(); // filled from the MPC's knots with `ActivePlan::load`
//! let mut frame = SensorFrame::default();
//! frame.q = [0.0, 0.5, -1.0, 0.0, 0.5, -1.0, 0.0, 0.5, -1.0, 0.0, 0.5, -1.0];
//! for k in 0..10 {
//!     frame.t = k as f64 * 1e-3;
//!     let out = robot.step(&frame, &plan); // never panics; a bad frame holds the last command
//!     assert!(out.status.is_ok());
//!     let _torques = out.command.tau;
//! }
//! # Ok::<(), onboard::OnboardError>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]

#[cfg(test)]
extern crate std;

pub mod adapt;
pub mod attitude;
pub mod error;
pub mod estimator;
pub mod footholds;
pub mod frame;
pub mod joints;
pub mod kf;
pub mod leg_control;
pub mod plan;
pub mod plane;

pub use adapt::{AdaptSettings, FrictionAdaptSettings, FrictionAdapter, ThrustLimit};
pub use error::OnboardError;
pub use estimator::{Estimate, Estimator, EstimatorSettings};
pub use frame::{ActuatorCommand, FrameLimits, ImuSample, LegJoints, SensorFrame, N_JOINTS};
pub use leg_control::{
    static_grf, LegCommand, LegController, LegControllerConfig, LegMode, LegOutput, LegState, PlanReference,
};
pub use plan::{ActivePlan, ContactSchedule, Knots, MAX_KNOTS};

use frame::{flat_from_legs, legs_from_flat};
use hrom::{layout, Params, N_LEGS};
use nalgebra::Vector3;

/// Settings of the onboard controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnboardSettings {
    /// The estimator.
    pub estimator: EstimatorSettings,
    /// Leg-controller gains.
    pub leg_control: LegControllerConfig,
    /// Radius of the ball feet (m). Default 0.015.
    pub foot_radius: f64,
    /// Thrusters available: with false the command's thrust is always zero. Default true.
    pub thrust: bool,
    /// Largest time step between two frames accepted (s); a longer gap is a fault. Default 0.05.
    pub max_frame_gap_s: f64,
    /// The friction coefficient the planner is configured with, μ_plan (–): where friction
    /// adaptation starts and returns to. Default 0.7.
    pub mu_plan: f64,
    /// The answers to slips and thrust faults ([`adapt`]). Friction adaptation acts only with
    /// `thrust` (without thrusters a lower μ_plan has nothing to hand the load to).
    pub adaptation: AdaptSettings,
}

impl Default for OnboardSettings {
    fn default() -> Self {
        Self {
            estimator: EstimatorSettings::default(),
            leg_control: LegControllerConfig::default(),
            foot_radius: 0.015,
            thrust: true,
            max_frame_gap_s: 0.05,
            mu_plan: 0.7,
            adaptation: AdaptSettings::default(),
        }
    }
}

/// What one [`Onboard::step`] produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The command to send to the actuators: the new one, or the previous one held when the
    /// frame was rejected.
    pub command: ActuatorCommand,
    /// `Ok` if the frame was used; the reason it was rejected otherwise (counted in
    /// [`Onboard::rejected_frames`]).
    pub status: Result<(), OnboardError>,
}

/// The onboard controller: estimator + leg controller, one [`Onboard::step`] per millisecond.
#[derive(Debug, Clone)]
pub struct Onboard {
    settings: OnboardSettings,
    params: Params,
    estimator: Estimator,
    legs: LegController,
    last: ActuatorCommand,
    output: LegOutput,
    reference: PlanReference,
    rejected: u64,
    last_error: Option<OnboardError>,
    frame_ok: bool,
    last_t: f64,
    has_output: bool,
    friction: FrictionAdapter,
    thrust_limit: ThrustLimit,
    /// Per leg: its planned stance has found the ground ([`LegControllerConfig::touchdown_seek`]).
    grounded: [bool; N_LEGS],
}

impl Onboard {
    /// Validates the settings and builds the controller for a robot with parameters `params`.
    pub fn new(settings: OnboardSettings, params: &Params) -> Result<Self, OnboardError> {
        error::check_range("max_frame_gap_s", settings.max_frame_gap_s, 1e-5, 10.0)?;
        error::check_range("mu_plan", settings.mu_plan, 1e-3, 10.0)?;
        settings.adaptation.validate()?;
        Ok(Self {
            settings,
            params: *params,
            estimator: Estimator::new(settings.estimator, params, settings.foot_radius)?,
            legs: LegController::new(settings.leg_control, params, settings.foot_radius)?,
            last: ActuatorCommand::default(),
            output: LegOutput::default(),
            reference: PlanReference::default(),
            rejected: 0,
            last_error: None,
            frame_ok: false,
            last_t: 0.0,
            has_output: false,
            // without thrusters nothing can take over what the feet no longer carry: a lower
            // μ_plan only makes the plans infeasible (measured: the thrust-less recipe at 30°
            // slid 0.3 m and fell with it on), so friction adaptation needs `thrust`
            friction: FrictionAdapter::new(
                FrictionAdaptSettings {
                    enabled: settings.adaptation.friction.enabled && settings.thrust,
                    ..settings.adaptation.friction
                },
                settings.mu_plan,
            ),
            thrust_limit: ThrustLimit::new(&settings.adaptation, params.thrust_max),
            grounded: [true; N_LEGS],
        })
    }

    /// The latest estimate (what the MPC plans from: [`Estimate::x`] in Ŝ, [`Estimate::slope`]).
    pub fn estimate(&self) -> &Estimate {
        self.estimator.estimate()
    }

    /// The leg reference used in the last accepted step.
    pub fn reference(&self) -> &PlanReference {
        &self.reference
    }

    /// The last leg-controller output, planning frame (torques and thrust before the body-frame
    /// conversion).
    pub fn output(&self) -> &LegOutput {
        &self.output
    }

    /// Frames (or references) rejected so far: bad values, time faults, unmappable legs.
    pub fn rejected_frames(&self) -> u64 {
        self.rejected
    }

    /// Why the last rejected frame was rejected.
    pub fn last_error(&self) -> Option<OnboardError> {
        self.last_error
    }

    /// The leg controller.
    pub fn leg_controller(&self) -> &LegController {
        &self.legs
    }

    /// μ_plan for the planner's next tick (–): the configured value, or lower after slips
    /// ([`adapt::FrictionAdapter`]).
    pub fn planner_mu(&self) -> f64 {
        self.friction.mu()
    }

    /// T_max for the planner's next tick (N): the robot's, or lower after a reported thrust
    /// fault ([`adapt::ThrustLimit`]).
    pub fn planner_thrust_max(&self) -> f64 {
        self.thrust_limit.thrust_max()
    }

    /// The propulsion unit reports the share of its thrust still available (–): a fan out.
    pub fn report_thrust_capacity(&mut self, capacity: f64) {
        self.thrust_limit.report(capacity);
    }

    /// The friction adapter (its slips and lowest μ_plan).
    pub fn friction_adapter(&self) -> &FrictionAdapter {
        &self.friction
    }

    /// One millisecond: [`Self::observe`] the frame, then [`Self::act`] on the plan.
    pub fn step(&mut self, frame: &SensorFrame, plan: &ActivePlan) -> Step {
        match self.observe(frame, plan) {
            Ok(()) => self.act(plan),
            Err(e) => Step { command: self.last, status: Err(e) },
        }
    }

    /// Checks `frame` and updates the estimate (stance trust from `plan`'s contact schedule, or
    /// all four feet down without a plan). A bad frame — non-finite or out-of-range values, time
    /// not advancing or jumping by more than `max_frame_gap_s`, a leg the kinematics cannot map
    /// — is rejected and counted, the estimate left as it was; never a panic.
    pub fn observe(&mut self, frame: &SensorFrame, plan: &ActivePlan) -> Result<(), OnboardError> {
        self.frame_ok = false;
        if let Err(e) = frame.check(&self.settings.estimator.frame_limits) {
            return Err(self.count(e));
        }
        let prev = self.estimator.estimate().t;
        if self.estimator.estimate().running && frame.t - prev > self.settings.max_frame_gap_s {
            return Err(self.count(OnboardError::Time { t: frame.t, previous: prev }));
        }
        let schedule = if plan.knots() > 0 { plan.schedule } else { ContactSchedule::STAND };
        if let Err(e) = self.estimator.step(frame, &schedule) {
            return Err(self.count(e));
        }
        self.friction.update(self.estimator.estimate());
        self.frame_ok = true;
        Ok(())
    }

    /// The command for the last observed frame: `plan` sampled at its time (without a plan:
    /// stand on all four feet at the current posture, statically balanced, no thrust) through
    /// the leg controller, thrust turned into the body frame. After a rejected frame, or if the
    /// reference cannot be mapped to the legs, the previous command is held.
    pub fn act(&mut self, plan: &ActivePlan) -> Step {
        if !self.frame_ok {
            let e = self.last_error.unwrap_or(OnboardError::Plan { reason: "no frame observed" });
            return Step { command: self.last, status: Err(e) };
        }
        let est = *self.estimator.estimate();
        let mut reference = match plan.reference(est.t, &self.params, self.settings.thrust) {
            Some(r) => r,
            None => self.stand(&est),
        };
        if self.settings.leg_control.touchdown_seek && plan.knots() > 0 {
            self.seek_touchdown(&mut reference, &plan.schedule, &est);
        }
        let rot = layout::rotation(&est.x);
        // a swinging leg's PD on the low-lag rates, a stance leg's on the low-noise ones
        let mut qd = legs_from_flat(&est.joint_qd);
        let qd_swing = legs_from_flat(&est.joint_qd_swing);
        for (leg, cmd) in reference.legs.iter().enumerate() {
            if cmd.mode == LegMode::Swing {
                qd[leg] = qd_swing[leg];
            }
        }
        let state = LegState { rotation: rot, q: legs_from_flat(&est.joint_q), qd };
        let mut out = self.output;
        if let Err(e) = self.legs.compute(&state, &est.gravity, &reference, &mut out) {
            self.count(e);
            return Step { command: self.last, status: Err(e) };
        }
        if !self.settings.thrust {
            out.thrust = Vector3::zeros();
        }
        // the commanded joint acceleration until the next frame: the reference's rate change
        let dt = est.t - self.last_t;
        if dt > 0.0 && self.has_output {
            let accel: [f64; N_JOINTS] =
                core::array::from_fn(|i| (out.qd_ref[i / 3][i % 3] - self.output.qd_ref[i / 3][i % 3]) / dt);
            self.estimator.set_joint_accel(&accel);
        }
        self.last_t = est.t;
        self.has_output = true;
        self.output = out;
        self.reference = reference;
        self.last =
            ActuatorCommand { tau: flat_from_legs(&out.torque), thrust_body: rot.transpose() * out.thrust };
        Step { command: self.last, status: Ok(()) }
    }

    /// A planned stance whose foot is not yet standing (the body filter's gate,
    /// [`Estimate::contact`]) stays a swing and reaches for the ground: its planned posture with
    /// the leg lengthened at `touchdown_reach_mps` since the planned touchdown, until the foot
    /// stands or `touchdown_wait_s` has passed; then the planned stance (GRF and PD) takes over.
    fn seek_touchdown(&mut self, reference: &mut PlanReference, schedule: &ContactSchedule, est: &Estimate) {
        let c = &self.settings.leg_control;
        let [_, r_max] = self.legs.geometry().length_range(&self.params);
        for leg in 0..N_LEGS {
            let cmd = &mut reference.legs[leg];
            if cmd.mode == LegMode::Swing {
                self.grounded[leg] = false;
                continue;
            }
            if self.grounded[leg] {
                continue;
            }
            let since = schedule
                .stance_progress(leg, est.t)
                .map_or(f64::INFINITY, |s| s * schedule.duty[leg] * schedule.period);
            if est.contact[leg] || since >= c.touchdown_wait_s {
                self.grounded[leg] = true;
                continue;
            }
            cmd.mode = LegMode::Swing;
            let r = cmd.q_ref.z + c.touchdown_reach_mps * since;
            cmd.q_ref.z = r.min(r_max);
            cmd.qd_ref.z = if r < r_max { c.touchdown_reach_mps } else { 0.0 };
        }
    }

    fn count(&mut self, e: OnboardError) -> OnboardError {
        self.rejected += 1;
        self.last_error = Some(e);
        e
    }

    /// Four feet down at the measured posture, weight shared statically ([`static_grf`]).
    fn stand(&self, est: &Estimate) -> PlanReference {
        let feet: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|leg| hrom::kinematics::foot_position(&self.params, &est.x, leg));
        let com = layout::position(&est.x);
        let grf = static_grf(self.params.mass, &com, &feet, [true; N_LEGS], &est.gravity, &Vector3::zeros());
        let mut r = PlanReference::stand(&Vector3::zeros(), &grf);
        for (leg, cmd) in r.legs.iter_mut().enumerate() {
            cmd.q_ref = layout::leg_q(&est.x, leg);
        }
        r
    }
}
