//! The controller side of the process boundary (`wair-cli control`): the onboard controller and
//! the MPC of a scenario behind the line protocol of [`crate::protocol`] — one reply line per
//! line in, in order, never a panic on what a client sends.
//!
//! Per frame it runs the same sequencing as the in-process closed loop: observe (sensor frame →
//! estimate) → [`Stepper::step`] (at an MPC tick: collect the plan in flight, activate it,
//! submit a new solve from the estimate) → act (the active plan → torques and body thrust). So
//! the Rapier plant driven through the pipe ([`crate::remote`]) reproduces `wair-cli simulate`
//! bit for bit in the default lockstep timing.
//!
//! Session: the client's hello is answered by the controller's ([`ControlSession::hello`]).
//! Then frames. Until the robot is released the controller calibrates (status `calibrating`):
//! frames with `t < 0` are the start-up hold (send `startup_hold_s` of them with the robot held
//! still, as `simulate` holds its plant), and the first frame at `t ≥ 0` after the estimator
//! has settled releases it — the MPC's initialisation solve runs from the estimate, its plan is
//! active from that frame on. While calibrating the command holds the initial posture with a
//! joint PD (`leg_control.kp_stance`, `kd_stance`), no thrust.
//!
//! A bad line (not JSON, a missing or unknown field, a wrong length, a non-finite value, a value
//! beyond the sensor's range, time going backwards or jumping) gets `status: "error"` naming the
//! field, and the previous command again; the count is `held`.
use crate::delayed_mpc::MpcInput;
use crate::protocol::{
    decode, ClientHello, ControllerHello, Diag, EstimateDiag, Incoming, LineError, PlanDiag, Rejected, Reply,
    RobotInfo, Status, JOINT_ORDER, PROTOCOL_VERSION, SCHEMA_PATH,
};
use crate::scenario::Scenario;
use crate::stepper::{Stepper, Timing};
use crate::RunError;
use hrom::kinematics::KneeLeg;
use hrom::Params;
use onboard::{ActuatorCommand, LegMode, Onboard, OnboardError, SensorFrame, N_JOINTS};
use std::collections::BTreeMap;
use wairlog::{ControlSample, JointSample, LogWriter, PlanSample, RunEnd};

/// Where the session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Waiting for the client's hello.
    Hello,
    /// Start-up: the estimator calibrates; no plan yet.
    Calibrating,
    /// Released: the MPC's plans drive the legs.
    Running,
}

/// The controller's own MCAP log: every frame (`/control`, `/joints`), every plan (`/mpc`,
/// `/plan`).
struct ControlLog {
    writer: LogWriter,
    plan: PlanSample,
}

/// The controller of one session.
pub struct ControlSession {
    scenario: Scenario,
    params: Params,
    initial_q: [f64; N_JOINTS],
    onboard: Onboard,
    stepper: Stepper,
    dt: f64,
    /// Largest step of sensor time between two frames (s): `max_frame_gap_s`.
    max_gap: f64,
    phase: Phase,
    hello: ClientHello,
    hold_q: Option<[f64; N_JOINTS]>,
    last: ActuatorCommand,
    held: u64,
    /// Time of the last frame that passed the time check.
    t_accepted: Option<f64>,
    /// Time of the last line with a readable time.
    t_seen: Option<f64>,
    log: Option<ControlLog>,
}

/// What one line did (besides its reply).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// The client's hello was accepted: the reply is the controller's hello.
    Hello,
    /// A frame was answered.
    Frame,
    /// The line was rejected.
    Rejected,
}

impl ControlSession {
    /// The controller of `sc` (validated here) with plans applied by `timing`.
    /// Errors for a scenario whose `estimator` is not `kf`: behind the boundary the controller
    /// has the sensor frames only.
    pub fn new(sc: &Scenario, timing: Timing) -> Result<Self, RunError> {
        sc.validate()?;
        if sc.estimator != crate::Estimator::Kf {
            return Err(RunError::NeedsSensorEstimator { estimator: sc.estimator.name() });
        }
        let pc = sc.plant_config();
        let params = pc.params();
        let settings = sc.onboard_settings(pc.foot_radius);
        let onboard = Onboard::new(settings, &params)?;
        // the planner starts from the prior θ̂ = 0; every solve carries the estimate's slope
        let stepper = Stepper::new(sc, &params, 0.0, timing)?;
        let (q0, _) =
            KneeLeg::from_params(&params).hrom_to_joints(&pc.initial.leg.into(), &Default::default())?;
        let initial_q = core::array::from_fn(|i| q0[i % 3]);
        Ok(Self {
            scenario: sc.clone(),
            params,
            initial_q,
            onboard,
            stepper,
            dt: pc.dt,
            max_gap: settings.max_frame_gap_s,
            phase: Phase::Hello,
            hello: ClientHello::default(),
            hold_q: None,
            last: ActuatorCommand::default(),
            held: 0,
            t_accepted: None,
            t_seen: None,
            log: None,
        })
    }

    /// Logs the session to `writer` from now on (the scenario goes into the log's metadata).
    pub fn set_log(&mut self, mut writer: LogWriter) {
        writer.set_config(serde_json::to_string(&self.scenario).unwrap_or_default());
        self.log = Some(ControlLog { writer, plan: PlanSample::default() });
    }

    /// Finishes the log, if one is written: its final path.
    pub fn finish(self, end: RunEnd) -> Result<Option<std::path::PathBuf>, RunError> {
        match self.log {
            Some(l) => Ok(Some(l.writer.finish(end)?)),
            None => Ok(None),
        }
    }

    /// The controller's hello: versions, rates, units, conventions, the robot's parameters.
    pub fn hello(&self) -> ControllerHello {
        let pc = self.scenario.plant_config();
        let p = &self.params;
        let geom = KneeLeg::from_params(p);
        let v = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        let strings = |kv: &[(&str, &str)]| -> BTreeMap<String, String> {
            kv.iter().map(|(k, v)| ((*k).to_owned(), (*v).to_owned())).collect()
        };
        ControllerHello {
            protocol: PROTOCOL_VERSION,
            wair_version: env!("CARGO_PKG_VERSION").into(),
            mode: match self.stepper.timing() {
                Timing::Lockstep => "lockstep",
                Timing::Immediate => "immediate",
                Timing::Realtime => "realtime",
            }
            .into(),
            dt: self.dt,
            mpc_rate_hz: self.scenario.mpc_rate_hz,
            startup_hold_s: self.scenario.startup_hold_s,
            joint_order: JOINT_ORDER.iter().map(|s| (*s).to_owned()).collect(),
            units: strings(&[
                ("t", "s"),
                ("imu.gyro", "rad/s"),
                ("imu.accel", "m/s^2"),
                ("imu.quat", "unit quaternion (w, x, y, z)"),
                ("joints.q", "rad"),
                ("joints.qd", "rad/s"),
                ("tau", "N m"),
                ("thrust_body", "N"),
            ]),
            conventions: strings(&[
                ("body_frame", "origin at the torso COM; x forward, y left, z up (REP-103)"),
                ("imu.gyro", "angular rate of the torso in the body frame"),
                (
                    "imu.accel",
                    "specific force R^T (a - g) in the body frame, at the torso COM: (0, 0, +9.81) standing level",
                ),
                ("imu.quat", "optional: body -> a gravity-aligned frame with z up and any yaw; only roll and pitch are used"),
                ("joint_order", "legs FR, FL, HR, HL x (frontal hip, sagittal hip, knee); index 3 leg + joint"),
                ("frontal_hip", "about the torso's +x at the hip; positive swings the foot to +y (left)"),
                ("sagittal_hip", "about the hip link's +y; positive swings the foot backwards"),
                ("knee", "about the thigh's +y at the knee; 0 straight, negative bent (the knee points backwards)"),
                ("tau", "torque on each joint about its axis (child link relative to parent), clamped to torque_max"),
                ("thrust_body", "one force on the torso at its COM in the body frame, norm <= thrust_max"),
                ("joints.qd", "optional: without it the controller differentiates q"),
                ("replies", "one line out per line in, in order; status error repeats the previous command"),
                ("start", "frames with t < 0 are the start-up hold (robot held still); release at the first t >= 0 once calibrated"),
            ]),
            robot: RobotInfo {
                name: match pc.robot {
                    sim::Robot::Husky => "husky",
                    sim::Robot::HuskyHardware => "husky_hardware",
                }
                .into(),
                mass_kg: p.mass,
                torso_mass_kg: p.torso_mass,
                link_mass_kg: p.link_mass,
                torso_inertia_kgm2: v(&p.inertia),
                com_offset_m: v(&p.com_offset),
                hip_offset_m: p.hip_offset.map(|h| v(&h)),
                thigh_m: geom.thigh,
                shin_m: geom.shin,
                foot_radius_m: pc.foot_radius,
                torque_max_nm: p.torque_max,
                thrust_max_n: p.thrust_max,
                gravity_mps2: p.gravity,
                joint_ranges_rad: [pc.joint_ranges.frontal, pc.joint_ranges.sagittal, pc.joint_ranges.knee],
            },
            initial_q: self.initial_q,
            schema: SCHEMA_PATH.into(),
        }
    }

    /// Replies so far that repeated the previous command.
    pub fn held(&self) -> u64 {
        self.held
    }

    /// Frames the onboard controller rejected so far.
    pub fn rejected_frames(&self) -> u64 {
        self.onboard.rejected_frames()
    }

    /// Whether the robot has been released (the MPC drives it).
    pub fn released(&self) -> bool {
        self.phase == Phase::Running
    }

    /// MPC ticks skipped because a solve was still running (realtime timing).
    pub fn skipped_ticks(&self) -> u64 {
        self.stepper.skipped_ticks()
    }

    /// The client's hello (default until one was accepted).
    pub fn client(&self) -> &ClientHello {
        &self.hello
    }

    /// Answers one line (without its newline) into `out` (one line, no newline). `Err` only for
    /// a failure of the controller itself (the MPC worker, the log), never for what the line
    /// says.
    pub fn handle(&mut self, line: &str, out: &mut String) -> Result<LineKind, RunError> {
        out.clear();
        let kind = match decode(line) {
            Err(rej) => {
                if rej.t.is_some() {
                    self.t_seen = rej.t;
                }
                self.reject(rej, out)?
            }
            Ok(Incoming::Hello(h)) => match self.accept_hello(h) {
                Ok(()) => {
                    out.push_str(&crate::protocol::hello_line(&self.hello()));
                    LineKind::Hello
                }
                Err(error) => self.reject(Rejected { t: None, error }, out)?,
            },
            Ok(Incoming::Frame(frame)) => match self.check_time(&frame) {
                Err(error) => self.reject(Rejected { t: Some(frame.t), error }, out)?,
                Ok(()) => {
                    let reply = self.frame(&frame)?;
                    self.log_frame(&frame, &reply)?;
                    encode(&reply, out)?;
                    if reply.status == Status::Error {
                        LineKind::Rejected
                    } else {
                        LineKind::Frame
                    }
                }
            },
        };
        Ok(kind)
    }

    fn accept_hello(&mut self, h: ClientHello) -> Result<(), LineError> {
        if self.phase != Phase::Hello {
            return Err(LineError::new("hello", "a second hello; the session has started"));
        }
        if let Some(dt) = h.dt {
            if (dt - self.dt).abs() > 1e-9 * self.dt {
                return Err(LineError::new(
                    "hello.dt",
                    format!(
                        "the controller runs at dt = {} s, the client at {dt} s: set [plant] dt in its --config",
                        self.dt
                    ),
                ));
            }
        }
        if let Some(q) = &h.initial_q {
            let r = self.scenario.estimation.frame_limits.joint_range;
            if let Some(i) = q.iter().position(|v| v.abs() > r) {
                return Err(LineError::new(format!("hello.initial_q[{i}]"), format!("beyond ±{r} rad")));
            }
        }
        self.hold_q = h.initial_q;
        self.hello = h;
        self.phase = Phase::Calibrating;
        Ok(())
    }

    /// Time must advance, by at most the onboard's largest frame gap (`max_frame_gap_s`, 50 ms
    /// by default), from the last frame that passed this check — or from the last line with a
    /// readable time, so that a glitch costs one error and a stream whose clock really moved
    /// resynchronises instead of being refused from then on. (A skipped frame is no fault: MPC
    /// ticks fall on sensor time.)
    fn check_time(&mut self, frame: &SensorFrame) -> Result<(), LineError> {
        if self.phase == Phase::Hello {
            return Err(LineError::new(
                "hello",
                "expected the client's hello first: {\"hello\": {\"protocol\": 1}}",
            ));
        }
        let t = frame.t;
        let seen = self.t_seen.replace(t);
        let Some(prev) = self.t_accepted else {
            self.t_accepted = Some(t);
            return Ok(());
        };
        let max_gap = self.max_gap;
        let follows = |p: f64| t > p && t - p <= max_gap;
        if follows(prev) || seen.is_some_and(follows) {
            self.t_accepted = Some(t);
            return Ok(());
        }
        if t <= prev {
            return Err(LineError::new(
                "t",
                format!("time went backwards or stood still: {t} s after {prev} s"),
            ));
        }
        Err(LineError::new(
            "t",
            format!(
                "time jumped by {} s ({t} s after {prev} s); frames must follow within {max_gap} s",
                t - prev
            ),
        ))
    }

    /// A frame that passed the protocol's checks.
    fn frame(&mut self, frame: &SensorFrame) -> Result<Reply, RunError> {
        if self.phase == Phase::Calibrating && frame.t > -0.5 * self.dt && self.onboard.estimate().ready {
            let input = MpcInput::from_onboard(&self.onboard, self.scenario.thrust);
            self.stepper.start(frame.t, &input)?;
            self.phase = Phase::Running;
            self.write_plan(frame.t)?;
            let mut reply = self.run(frame)?;
            if let Some(d) = reply.diag.as_mut() {
                d.plan = Some(self.plan_diag(frame.t, true));
            }
            return Ok(reply);
        }
        match self.phase {
            Phase::Running => self.run(frame),
            _ => Ok(self.calibrate(frame)),
        }
    }

    /// Start-up: the frame through the estimator with no plan; the posture held by a joint PD.
    fn calibrate(&mut self, frame: &SensorFrame) -> Reply {
        let observed = self.onboard.observe(frame, self.stepper.active());
        let q0 = *self.hold_q.get_or_insert(frame.q);
        let e = self.onboard.estimate();
        let g = &self.scenario.leg_control;
        let qd = frame.qd.unwrap_or(e.joint_qd);
        let tmax = self.params.torque_max;
        let status = match observed {
            Ok(()) => {
                self.last = ActuatorCommand {
                    tau: core::array::from_fn(|i| {
                        (g.kp_stance[i % 3] * (q0[i] - frame.q[i]) - g.kd_stance[i % 3] * qd[i])
                            .clamp(-tmax, tmax)
                    }),
                    thrust_body: nalgebra::Vector3::zeros(),
                };
                Ok(())
            }
            Err(e) => Err(e),
        };
        self.reply(frame.t, status, Status::Calibrating, observed.is_ok(), None)
    }

    /// Released: observe → the MPC's step → act, as the closed loop.
    fn run(&mut self, frame: &SensorFrame) -> Result<Reply, RunError> {
        let observed = self.onboard.observe(frame, self.stepper.active());
        let (onboard, thrust) = (&self.onboard, self.scenario.thrust);
        let activated = self.stepper.step(frame.t, || Ok(MpcInput::from_onboard(onboard, thrust)))?;
        let step = self.onboard.act(self.stepper.active());
        self.last = step.command;
        let plan = match activated {
            Some(t_tick) => {
                self.write_plan(t_tick)?;
                Some(self.plan_diag(t_tick, false))
            }
            None => None,
        };
        Ok(self.reply(frame.t, step.status, Status::Ok, observed.is_ok(), plan))
    }

    fn plan_diag(&self, t: f64, init: bool) -> PlanDiag {
        let r = self.stepper.report();
        PlanDiag {
            t,
            init,
            solve_ms: r.solve_time_s * 1e3,
            scp_iterations: r.scp_iterations as u64,
            status: r.status.as_str().into(),
        }
    }

    fn reply(
        &mut self,
        t: f64,
        status: Result<(), OnboardError>,
        ok: Status,
        observed: bool,
        plan: Option<PlanDiag>,
    ) -> Reply {
        let diag = self.hello.diagnostics.then(|| Diag {
            stance: self.onboard.reference().legs.map(|l| l.mode == LegMode::Stance),
            rejected_frames: self.onboard.rejected_frames(),
            estimate: observed.then(|| EstimateDiag::of(self.onboard.estimate())),
            plan,
        });
        let (status, error, held) = match status {
            Ok(()) => (ok, None, None),
            Err(e) => {
                self.held += 1;
                (Status::Error, Some(onboard_error(&e)), Some(self.held))
            }
        };
        Reply {
            t: Some(t),
            tau: self.last.tau,
            thrust_body: self.last.thrust_body.into(),
            status,
            error,
            held,
            diag,
        }
    }

    /// A line that was not used: the previous command again, counted.
    fn reject(&mut self, rej: Rejected, out: &mut String) -> Result<LineKind, RunError> {
        self.held += 1;
        let reply = Reply {
            t: rej.t,
            tau: self.last.tau,
            thrust_body: self.last.thrust_body.into(),
            status: Status::Error,
            error: Some(rej.error),
            held: Some(self.held),
            diag: None,
        };
        if let Some(log) = self.log.as_mut() {
            let t = rej.t.or(self.t_accepted).unwrap_or(0.0);
            let sample = ControlSample {
                status: "error".into(),
                error: reply.error.as_ref().map(|e| e.to_string()).unwrap_or_default(),
                thrust_body: reply.thrust_body,
                held: self.held,
                ..Default::default()
            };
            log.writer.write(ns(t), &sample)?;
        }
        encode(&reply, out)?;
        Ok(LineKind::Rejected)
    }

    fn write_plan(&mut self, t: f64) -> Result<(), RunError> {
        if let Some(log) = self.log.as_mut() {
            crate::recorder::write_mpc(&mut log.writer, &mut log.plan, t, self.stepper.plan())?;
        }
        Ok(())
    }

    fn log_frame(&mut self, frame: &SensorFrame, reply: &Reply) -> Result<(), RunError> {
        let Some(log) = self.log.as_mut() else { return Ok(()) };
        let e = self.onboard.estimate();
        let t = ns(frame.t);
        let v = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        log.writer.write(t, &JointSample::new(frame.q, frame.qd.unwrap_or(e.joint_qd), reply.tau))?;
        let sample = ControlSample {
            status: match reply.status {
                Status::Ok => "ok",
                Status::Calibrating => "calibrating",
                Status::Error => "error",
            }
            .into(),
            error: reply.error.as_ref().map(|e| e.to_string()).unwrap_or_default(),
            gyro: v(&frame.imu.gyro),
            accel: v(&frame.imu.accel),
            thrust_body: reply.thrust_body,
            velocity_est: v(&e.velocity_o),
            height_est: e.height,
            slope_est_deg: e.slope.to_degrees(),
            held: self.held,
        };
        log.writer.write(t, &sample)?;
        Ok(())
    }
}

/// Log time of sensor time `t`: the start-up hold (t < 0) is logged at 0.
fn ns(t: f64) -> u64 {
    wairlog::ns_from_secs(t.max(0.0))
}

/// The field an onboard rejection names.
fn onboard_error(e: &OnboardError) -> LineError {
    let field = match e {
        OnboardError::NonFinite { field } | OnboardError::OutOfRange { field, .. } => (*field).to_owned(),
        OnboardError::Time { .. } => "t".into(),
        OnboardError::Plan { .. } => "plan".into(),
        OnboardError::Leg { leg, .. } => format!("joints.q (leg {})", ["FR", "FL", "HR", "HL"][*leg]),
        OnboardError::Model(_) => "joints.q".into(),
    };
    LineError::new(field, e.to_string())
}

fn encode(reply: &Reply, out: &mut String) -> Result<(), RunError> {
    // a NaN or infinite number is an error naming its field, never `null` on the wire
    let text = outfile::json::to_string(reply).map_err(|e| match e {
        outfile::json::Error::NonFinite(n) => RunError::NonFinite(n),
        outfile::json::Error::Encode(e) => RunError::Internal(format!("encoding a reply: {e}")),
    })?;
    out.push_str(&text);
    Ok(())
}
