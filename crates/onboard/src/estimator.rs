//! The state estimator: what the robot knows of itself from the IMU and the joint encoders
//! (DESIGN §8). One [`Estimator::step`] per sensor frame:
//!
//! 1. joint angles → rates ([`crate::joints`]), and both → HROM leg coordinates
//!    ([`hrom::kinematics::KneeLeg::joints_to_hrom`]);
//! 2. attitude propagated with the gyro ([`crate::attitude`]), pulled by the IMU's orientation
//!    output if there is one;
//! 3. the body filter ([`crate::kf`]) propagated with the accelerometer and corrected with the
//!    legs' kinematics, stance trust from the plan's contact schedule (ramped over the first and
//!    last `trust_ramp` of each stance, as MIT's filter does) and gated per foot;
//! 4. the filter's velocity correction turned into the attitude's tilt correction;
//! 5. the ground plane ([`crate::plane`]) refitted through the trusted stance footholds, the
//!    slope frame Ŝ rebuilt on it and the filter's axes turned with it. Ŝ's x is the walking
//!    direction: while the plane settles, the body's x on the plane; from then on carried along
//!    with the plane's turn (the smallest rotation taking the old normal to the new one), so the
//!    heading of a flat approach becomes "up" on a wall, and an overhang's "up" stays up.
//!
//! Start-up: the first `calibration_s` of frames must come from the robot at rest (held or
//! standing): their mean specific force levels the attitude and their mean rate is the gyro
//! bias. From then on the estimator runs; [`Estimate::ready`] says when the plane's level prior
//! has faded (the controller should not walk before).
#![allow(non_snake_case)]
#![allow(clippy::needless_range_loop)] // legs index parallel arrays

use crate::attitude::{AttitudeFilter, AttitudeSettings};
use crate::error::{check_range, OnboardError};
use crate::footholds::FootholdMap;
use crate::frame::{FrameLimits, SensorFrame, N_JOINTS};
use crate::joints::{JointFilter, JointFilterSettings};
use crate::kf::{BodyKf, FootObservation, KfSettings};
use crate::plan::ContactSchedule;
use crate::plane::{GroundPlane, PlaneSettings};
use hrom::kinematics::{foot_from_hip, KneeLeg};
use hrom::{layout, Params, State, N_LEGS};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Settings of the estimator (TOML `[estimation]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorSettings {
    /// Attitude filter.
    pub attitude: AttitudeSettings,
    /// Body Kalman filter.
    pub kf: KfSettings,
    /// Ground-plane fit.
    pub plane: PlaneSettings,
    /// Joint-rate filter.
    pub joints: JointFilterSettings,
    /// Ranges a sensor frame must respect.
    pub frame_limits: FrameLimits,
    /// Trust ramps in over the first and out over the last `trust_ramp` of a stance (fraction of
    /// the stance, –). Default 0.2 (MIT).
    pub trust_ramp: f64,
    /// Length of the calibration at rest at start-up (s). Default 0.2.
    pub calibration_s: f64,
    /// Each foot's own ground ([`Estimate::foot_normals`], [`Estimate::foot_grounds`]) from the
    /// footholds of all four feet ([`crate::footholds`]), for terrains of several facets (a flat
    /// approach meeting a slope, a crest). Default true: a terrain nobody described to the
    /// controller may have facets, and on a single slope it costs little (seed 0, 0–135°, with
    /// the other terrain defaults: slip within 0.05 mm of the single plane's on 0–105°, 5.0 mm
    /// against 2.8 at 120°, 3.4 against 6.1 at 135°; README, Results). With it the stance feet's
    /// heights are not pinned to the plane (they stand on facets of their own), and the plane
    /// forgets in `plane.facet_memory_s` while a foot's ground departs from it. Off, with
    /// `local_normal_deg` 15, no touchdown seek and the MPC's cones about the plane, is the single
    /// plane of earlier revisions (`configs/single-plane.toml`).
    pub local_grounds: bool,
    /// A foot's own ground departs from the plane when the foothold map's normal there differs
    /// from the plane's by more than this (deg; three footholds ≥ 15 mm apart with ≈ 1–2 mm of
    /// noise are worth a few degrees). Default 5 (measured over six
    /// two-facet profiles, seeds 0–15: 10° completed 67 of 96 runs and fell in 11, 5° completed
    /// 86 and fell in 3 — at 10° the hind feet on the old facet planned their cones about a plane
    /// up to 10–12° off their ground, out of μ_plan's margin; over seeds 0–7, 7°, 3° and 2° were
    /// no better than 5°. An earlier revision measured 2° and 5° slipping more at flat → 30°;
    /// 5° now keeps it within 1 cm in 16 of 16).
    pub local_normal_deg: f64,
    /// Where a swinging foot's ground is looked up in the foothold map: this far ahead of its
    /// hip along Ŝ's x (m, [0, 0.5]; ≈ where the planner lands it: half a stance's travel at the
    /// commanded speed plus the rest of the swing's). Default 0.04.
    pub ground_lookahead_m: f64,
    /// The planner's stance lean λ (–, [0, 1]) and reference COM height (m, (0, 1]): a swinging
    /// foot's ground is looked up where the planner lands it, its hip plus
    /// `ground_lookahead_m` plus the lean's down-slope shift ([`hrom::kinematics::lean_shift`]
    /// on θ̂). Not in the TOML: whoever runs the planner sets them from its reference (`wair`
    /// does, from the scenario). Default 0 (no shift) and 0.2585.
    #[serde(skip)]
    pub landing_lean: f64,
    /// See `landing_lean` (m).
    #[serde(skip)]
    pub landing_height_m: f64,
    /// Joint rates of a standing leg from the body's estimated motion (its contact point does not
    /// move: `q̇ = −J_c⁻¹ (Rᵀ v̂ + ω × l_c)`) instead of the differentiated encoders, whose rates
    /// lag a touchdown by 10–30 ms. Measured at 90° with the stance damping at `kd_stance` 0.3:
    /// 11.5 mm of slip per stance on the encoder rates, 3.4 mm on these. Default false: the
    /// stance damping's default is 0.15 instead, with which the encoder rates slip 2.5 mm at 90°
    /// (README, Results) and no model of the contact point enters the rates.
    pub stance_rates_from_body: bool,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            attitude: AttitudeSettings::default(),
            kf: KfSettings::default(),
            plane: PlaneSettings::default(),
            joints: JointFilterSettings::default(),
            frame_limits: FrameLimits::default(),
            trust_ramp: 0.2,
            calibration_s: 0.2,
            local_grounds: true,
            local_normal_deg: 5.0,
            ground_lookahead_m: 0.04,
            landing_lean: 0.0,
            landing_height_m: 0.2585,
            stance_rates_from_body: false,
        }
    }
}

impl EstimatorSettings {
    /// Time at rest before [`Estimate::ready`] can hold: the calibration, then the fade of the
    /// plane's level prior ([`PlaneSettings::prior_fade_s`]) (s); 0.48 s with the defaults.
    pub fn settle_s(&self) -> f64 {
        self.calibration_s + self.plane.prior_fade_s()
    }

    /// Checks every entry; the error names the field.
    pub fn validate(&self) -> Result<(), OnboardError> {
        self.attitude.validate()?;
        self.kf.validate()?;
        self.plane.validate()?;
        self.joints.validate()?;
        let l = &self.frame_limits;
        check_range("estimation.frame_limits.gyro_range", l.gyro_range, 1e-3, 1e4)?;
        check_range("estimation.frame_limits.accel_range", l.accel_range, 1.0, 1e5)?;
        check_range("estimation.frame_limits.joint_range", l.joint_range, 0.1, 100.0)?;
        check_range("estimation.frame_limits.joint_rate_range", l.joint_rate_range, 0.1, 1e5)?;
        check_range("estimation.trust_ramp", self.trust_ramp, 0.0, 0.5)?;
        check_range("estimation.calibration_s", self.calibration_s, 1e-3, 60.0)?;
        check_range("estimation.local_normal_deg", self.local_normal_deg, 0.0, 90.0)?;
        check_range("estimation.ground_lookahead_m", self.ground_lookahead_m, 0.0, 0.5)?;
        check_range("estimation.landing_lean", self.landing_lean, 0.0, 1.0)?;
        check_range("estimation.landing_height_m", self.landing_height_m, 1e-3, 1.0)
    }
}

/// What the estimator knows after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Time of the frame (s).
    pub t: f64,
    /// Running (calibration done).
    pub running: bool,
    /// Running and the plane's level prior has faded: fit to walk on.
    pub ready: bool,
    /// HROM state in Ŝ (ground plane z = 0 through the foot-ball centres): legs from the
    /// encoders, attitude `R_Ŝb`, position, body rate, velocity.
    pub x: State,
    /// Slope θ̂ of the plane along Ŝ's x axis (the walking direction), for the planner's
    /// `g_S(θ̂)` (rad, (−π, π]: negative walking down).
    pub slope: f64,
    /// Gravity in Ŝ (m/s²) — the full vector (its y part is nonzero when the heading is not the
    /// plane's steepest line).
    pub gravity: Vector3<f64>,
    /// Axes of Ŝ in O (columns x̂, ŷ, n̂).
    pub slope_axes: Matrix3<f64>,
    /// Attitude `R̂_Ob` (body → O).
    pub rotation_o: Matrix3<f64>,
    /// Body position in O (m).
    pub position_o: Vector3<f64>,
    /// Body velocity in O (m/s).
    pub velocity_o: Vector3<f64>,
    /// Height of the body COM above the plane of the foot-ball centres (m).
    pub height: f64,
    /// Stance trust per foot this step (–).
    pub trust: [f64; N_LEGS],
    /// Feet whose stance measurements were used (trusted and consistent) this step.
    pub contact: [bool; N_LEGS],
    /// Speed of each trusted (stance) foot against the body filter's predicted velocity this
    /// step (m/s; 0 for feet in swing): a standing foot reads the filter's noise, a sliding one
    /// its slip ([`crate::kf::BodyKf::foot_speeds`]).
    pub foot_speed: [f64; N_LEGS],
    /// The body filter's foot positions (foot-ball centres) in O (m): the footholds of the
    /// standing feet, the kinematic feet of the others.
    pub feet_o: [Vector3<f64>; N_LEGS],
    /// The ground normal under each foot, Ŝ frame (unit): the plane's normal, or — with
    /// `local_grounds`, where the foothold map ([`crate::footholds`]) says the ground there
    /// departs from the plane by more than `local_normal_deg` (a foot on another facet) — the
    /// map's normal, level sideways with the plane. "There": under a standing foot its
    /// foothold, for a swinging one `ground_lookahead_m` ahead of its hip.
    pub foot_normals: [Vector3<f64>; N_LEGS],
    /// Each foot's own ground where it departs from the plane (the same test as
    /// `foot_normals`): a point on the map's ground and that normal, Ŝ frame (z from the
    /// plane). `None`: the plane.
    pub foot_grounds: [Option<(Vector3<f64>, Vector3<f64>)>; N_LEGS],
    /// Gyro bias estimate (rad/s, body).
    pub gyro_bias: Vector3<f64>,
    /// Joint angles as used (the encoders'), flat (rad).
    pub joint_q: [f64; N_JOINTS],
    /// Joint rates as used by the stance legs and the leg odometry (the drives' or the
    /// filter's at `joints.bandwidth_hz`), flat (rad/s).
    pub joint_qd: [f64; N_JOINTS],
    /// Joint rates for the swinging legs' PD (the drives' or the filter's at
    /// `joints.swing_bandwidth_hz`), flat (rad/s).
    pub joint_qd_swing: [f64; N_JOINTS],
}

impl Default for Estimate {
    fn default() -> Self {
        Self {
            t: 0.0,
            running: false,
            ready: false,
            x: State::zeros(),
            slope: 0.0,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            slope_axes: Matrix3::identity(),
            rotation_o: Matrix3::identity(),
            position_o: Vector3::zeros(),
            velocity_o: Vector3::zeros(),
            height: 0.0,
            trust: [0.0; N_LEGS],
            contact: [false; N_LEGS],
            foot_speed: [0.0; N_LEGS],
            feet_o: [Vector3::zeros(); N_LEGS],
            foot_normals: [Vector3::z(); N_LEGS],
            foot_grounds: [None; N_LEGS],
            gyro_bias: Vector3::zeros(),
            joint_q: [0.0; N_JOINTS],
            joint_qd: [0.0; N_JOINTS],
            joint_qd_swing: [0.0; N_JOINTS],
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Calibration {
    t0: f64,
    n: u32,
    accel: Vector3<f64>,
    gyro: Vector3<f64>,
}

#[derive(Debug, Clone)]
struct Running {
    kf: BodyKf,
    plane: GroundPlane,
    /// Axes A of the filter = Ŝ axes in O.
    axes: Matrix3<f64>,
    /// The walking direction (O frame, unit, in the plane): the body's x on the ground while
    /// the plane settles, then carried along as the ground turns (module docs).
    heading: Vector3<f64>,
    /// Each foot's last foothold (O frame).
    footholds: [Option<Vector3<f64>>; N_LEGS],
    /// All feet's recent footholds: each foot's own ground.
    map: FootholdMap,
    /// Whether each foot's current stance has its foothold (cleared when its trust falls to 0).
    standing: [bool; N_LEGS],
}

/// The estimator. Sized once in [`Estimator::new`]; a step allocates nothing.
#[derive(Debug, Clone)]
pub struct Estimator {
    settings: EstimatorSettings,
    params: Params,
    foot_radius: f64,
    leg: KneeLeg,
    attitude: AttitudeFilter,
    joints: JointFilter,
    swing_joints: JointFilter,
    calib: Calibration,
    run: Option<Running>,
    t_prev: Option<f64>,
    est: Estimate,
    joint_accel: [f64; N_JOINTS],
}

impl Estimator {
    /// An estimator for a robot with parameters `params` (hip offsets, leg lengths, gravity)
    /// and ball feet of radius `foot_radius` (m).
    pub fn new(settings: EstimatorSettings, params: &Params, foot_radius: f64) -> Result<Self, OnboardError> {
        settings.validate()?;
        params.validate()?;
        check_range("foot_radius", foot_radius, 0.0, 0.1)?;
        Ok(Self {
            settings,
            params: *params,
            foot_radius,
            leg: KneeLeg::from_params(params),
            attitude: AttitudeFilter::new(settings.attitude),
            joints: JointFilter::new(settings.joints.bandwidth_hz),
            swing_joints: JointFilter::new(settings.joints.swing_bandwidth_hz),
            calib: Calibration { t0: 0.0, n: 0, accel: Vector3::zeros(), gyro: Vector3::zeros() },
            run: None,
            t_prev: None,
            est: Estimate::default(),
            joint_accel: [0.0; N_JOINTS],
        })
    }

    /// Settings in use.
    pub fn settings(&self) -> &EstimatorSettings {
        &self.settings
    }

    /// The latest estimate.
    pub fn estimate(&self) -> &Estimate {
        &self.est
    }

    /// The joint accelerations the legs are commanded to follow until the next frame (rad/s²,
    /// flat): the joint-rate filter's known input ([`crate::joints`]).
    pub fn set_joint_accel(&mut self, accel: &[f64; N_JOINTS]) {
        self.joint_accel = *accel;
    }

    /// Stance trust of a leg from the schedule at `t` (ramps at both ends of the stance).
    fn trust(&self, schedule: &ContactSchedule, leg: usize, t: f64) -> f64 {
        let Some(s) = schedule.stance_progress(leg, t) else { return 0.0 };
        let ramp = self.settings.trust_ramp;
        if ramp <= 0.0 {
            return 1.0;
        }
        (s / ramp).min((1.0 - s) / ramp).clamp(0.0, 1.0)
    }

    /// One step with `frame` (already checked, see [`SensorFrame::check`]) and the contact
    /// schedule of the active plan (`ContactSchedule::STAND` while standing). Errors leave the
    /// estimate as it was: a frame whose time does not advance, or a leg posture the kinematics
    /// cannot map.
    pub fn step(
        &mut self,
        frame: &SensorFrame,
        schedule: &ContactSchedule,
    ) -> Result<&Estimate, OnboardError> {
        let dt = match self.t_prev {
            None => 0.0,
            Some(tp) if frame.t > tp => frame.t - tp,
            Some(tp) => return Err(OnboardError::Time { t: frame.t, previous: tp }),
        };
        // legs first (they can fail: then nothing of the state has moved yet); the encoders'
        // angles as they are (a count is 0.38 mrad), their rates filtered unless the drives
        // report them
        let (mut joints, mut swing_joints) = (self.joints, self.swing_joints);
        let (qd, qd_swing): ([f64; N_JOINTS], [f64; N_JOINTS]) = match frame.qd {
            Some(v) => (v, v),
            None => (
                *joints.update(&frame.q, &self.joint_accel, dt.max(1e-6)).1,
                *swing_joints.update(&frame.q, &self.joint_accel, dt.max(1e-6)).1,
            ),
        };
        let q = &frame.q;
        let mut qh = [Vector3::zeros(); N_LEGS];
        let mut qhd = [Vector3::zeros(); N_LEGS];
        let qj: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|leg| Vector3::new(q[3 * leg], q[3 * leg + 1], q[3 * leg + 2]));
        let qdj: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|leg| Vector3::new(qd[3 * leg], qd[3 * leg + 1], qd[3 * leg + 2]));
        for leg in 0..N_LEGS {
            let (a, b) = self
                .leg
                .joints_to_hrom(&qj[leg], &qdj[leg])
                .map_err(|error| OnboardError::Leg { leg, error })?;
            qh[leg] = a;
            qhd[leg] = b;
        }
        (self.joints, self.swing_joints) = (joints, swing_joints);
        self.est.joint_q = frame.q;
        self.est.joint_qd = qd;
        self.est.joint_qd_swing = qd_swing;
        self.t_prev = Some(frame.t);
        let f_b = frame.imu.accel;
        let gyro = frame.imu.gyro;
        if self.run.is_none() {
            let c = &mut self.calib;
            if c.n == 0 {
                c.t0 = frame.t;
            }
            c.n += 1;
            c.accel += f_b;
            c.gyro += gyro;
            let n = f64::from(c.n);
            self.attitude.init_at_rest(&(c.accel / n), &(c.gyro / n));
            if frame.t - c.t0 + 0.5 * dt >= self.settings.calibration_s {
                self.start(&qh);
            }
            self.fill(frame.t, &qh, &qhd, &gyro, [0.0; N_LEGS]);
            return Ok(&self.est);
        }
        // 2. attitude
        self.attitude.predict(&gyro, dt);
        if let Some(quat) = frame.imu.quat {
            self.attitude.correct_orientation(&quat, dt);
        }
        let omega = self.attitude.omega(&gyro);
        let trust: [f64; N_LEGS] = core::array::from_fn(|leg| self.trust(schedule, leg, frame.t));
        let g_o = Vector3::new(0.0, 0.0, -self.params.gravity);
        let r_ob = *self.attitude.rotation();
        let run = self.run.as_mut().ok_or(OnboardError::Plan { reason: "estimator not started" })?;
        // 3. body filter in the A (= Ŝ) axes
        let axes = run.axes;
        let a_a = axes.transpose() * (r_ob * f_b + g_o);
        run.kf.predict(&a_a, &trust, dt);
        let r_ab = axes.transpose() * r_ob;
        // A standing ball foot rolls: its centre moves with the shin, its contact point (the
        // material point `foot_radius` below the centre along the ground normal) does not. The
        // body velocity it implies is that of the contact point (measured in the plant: the
        // centre of a stance foot creeps at 7 % of the body speed).
        let offset_b = r_ab.transpose() * Vector3::new(0.0, 0.0, -self.foot_radius);
        let obs: [FootObservation; N_LEGS] = core::array::from_fn(|leg| {
            let l = self.params.hip_offset[leg] + foot_from_hip(&qh[leg]);
            let jc = self.leg.contact_jacobian(&qj[leg], &offset_b);
            let dl = omega.cross(&(l + offset_b)) + jc * qdj[leg];
            FootObservation { position: r_ab * l, velocity: r_ab * dl, trust: trust[leg] }
        });
        // the plane's height as a measurement of the stance feet's: on one plane only (with
        // local grounds the feet stand on facets of their own)
        let plane_z = (run.plane.settled() && !self.settings.local_grounds).then(|| run.plane.offset());
        run.kf.update(&obs, plane_z);
        // 4. tilt from the leg odometry: the trusted, accepted stance feet's body velocity
        let accepted = run.kf.accepted();
        if self.settings.stance_rates_from_body {
            let v_b = r_ab.transpose() * run.kf.velocity();
            for leg in 0..N_LEGS {
                if trust[leg] <= 0.0 {
                    continue;
                }
                let l_c = self.params.hip_offset[leg] + foot_from_hip(&qh[leg]) + offset_b;
                let jc = self.leg.contact_jacobian(&qj[leg], &offset_b);
                if let Some(inv) = jc.try_inverse() {
                    let rate = inv * -(v_b + omega.cross(&l_c));
                    if let Ok((_, hd)) = self.leg.joints_to_hrom(&qj[leg], &rate) {
                        qhd[leg] = hd;
                        for j in 0..3 {
                            self.est.joint_qd[3 * leg + j] = rate[j];
                        }
                    }
                }
            }
        }
        let (mut v_b, mut w) = (Vector3::zeros(), 0.0);
        for leg in 0..N_LEGS {
            if accepted[leg] {
                v_b -= r_ab.transpose() * obs[leg].velocity * trust[leg];
                w += trust[leg];
            }
        }
        if dt > 0.0 {
            let v_b = (w > 1e-9).then(|| v_b / w);
            self.attitude.aid(&f_b, &g_o, v_b.as_ref(), dt);
        }
        // 5. plane and Ŝ
        // the short memory while a foot stood on a facet of its own at the last step
        let on_facets = self.est.foot_grounds.iter().any(Option::is_some);
        run.plane.decay(dt, on_facets);
        for leg in 0..N_LEGS {
            if accepted[leg] {
                run.plane.add(&(axes * run.kf.foot(leg)), trust[leg] * dt);
            }
        }
        let n_old = *run.plane.normal();
        run.plane.refit(&(axes * run.kf.position()));
        if self.settings.plane.level_sideways {
            // the horizontal normal of the walking direction's vertical plane; none while the
            // heading is within ≈ 6° of plumb (a wall's "up": no vertical plane to keep)
            let side = g_o.cross(&run.heading);
            if side.norm() > 0.1 * self.params.gravity {
                run.plane.level_along(&side.normalize());
            }
        }
        let n_new = *run.plane.normal();
        if run.plane.settled() {
            // carried along as the ground turns: a flat approach's heading becomes a wall's "up"
            run.heading = crate::attitude::shortest_arc(&n_old, &n_new) * run.heading;
        } else {
            let body_x = r_ob * Vector3::x();
            let on_plane = body_x - n_new * n_new.dot(&body_x);
            if on_plane.norm() > 1e-6 {
                run.heading = on_plane.normalize();
            }
        }
        let new_axes = run.plane.slope_axes(&run.heading);
        run.kf.rotate(&(new_axes.transpose() * axes));
        run.axes = new_axes;
        // footholds of new stances, and each foot's own ground from the map of them
        for leg in 0..N_LEGS {
            // once per scheduled stance, at its first accepted step (the filter's gate may
            // reject a foot now and then within a stance: that is not a new foothold)
            if accepted[leg] && !run.standing[leg] {
                let p = new_axes * run.kf.foot(leg);
                run.footholds[leg] = Some(p);
                run.map.add(&p);
                run.standing[leg] = true;
            } else if trust[leg] <= 0.0 {
                run.standing[leg] = false;
            }
        }
        self.est.foot_normals = [Vector3::z(); N_LEGS];
        self.est.foot_grounds = [None; N_LEGS];
        if self.settings.local_grounds {
            let cos_local = libm::cos(self.settings.local_normal_deg.to_radians());
            let offset = Vector3::new(0.0, 0.0, run.plane.offset());
            let body = run.kf.position();
            // the planner's lean on θ̂: where it lands a foot
            let (_, slope) = gravity_in(&new_axes, &g_o);
            let lean = hrom::kinematics::lean_shift(
                self.settings.landing_lean,
                self.settings.landing_height_m,
                slope,
                &self.params,
            );
            for leg in 0..N_LEGS {
                // a standing foot's cone about the ground under it; a swinging foot's about
                // where it lands, ahead of its hip
                let s = match (run.standing[leg], run.footholds[leg]) {
                    (true, Some(p)) => (new_axes.transpose() * p).x,
                    _ => {
                        let hip = body + new_axes.transpose() * (r_ob * self.params.hip_offset[leg]);
                        hip.x + self.settings.ground_lookahead_m + lean
                    }
                };
                if let Some((q, n)) = run.map.ground(&new_axes, s, &body) {
                    if n.z < cos_local {
                        self.est.foot_normals[leg] = n;
                        self.est.foot_grounds[leg] = Some((q - offset, n));
                    }
                }
            }
        }
        self.fill(frame.t, &qh, &qhd, &gyro, trust);
        self.est.contact = accepted;
        self.est.foot_speed = self.run.as_ref().map_or([0.0; N_LEGS], |r| r.kf.foot_speeds());
        Ok(&self.est)
    }

    /// Ends the calibration: filter, plane and axes from the levelled attitude and the feet.
    fn start(&mut self, qh: &[Vector3<f64>; N_LEGS]) {
        let r = *self.attitude.rotation();
        let feet: [Vector3<f64>; N_LEGS] =
            core::array::from_fn(|leg| r * (self.params.hip_offset[leg] + foot_from_hip(&qh[leg])));
        let centroid = feet.iter().sum::<Vector3<f64>>() / N_LEGS as f64;
        let mut plane = GroundPlane::new(self.settings.plane, &centroid);
        for f in &feet {
            plane.add(f, 1e-3);
        }
        plane.refit(&Vector3::zeros());
        let body_x = r * Vector3::x();
        let n = *plane.normal();
        let on_plane = body_x - n * n.dot(&body_x);
        let heading = if on_plane.norm() > 1e-6 { on_plane.normalize() } else { Vector3::x() };
        let axes = plane.slope_axes(&heading);
        let feet_a = feet.map(|f| axes.transpose() * f);
        self.run = Some(Running {
            kf: BodyKf::new(self.settings.kf, &Vector3::zeros(), &feet_a),
            plane,
            axes,
            heading,
            footholds: [None; N_LEGS],
            map: FootholdMap::default(),
            standing: [false; N_LEGS],
        });
    }

    /// Writes the estimate from the current filter states.
    fn fill(
        &mut self,
        t: f64,
        qh: &[Vector3<f64>; N_LEGS],
        qhd: &[Vector3<f64>; N_LEGS],
        gyro: &Vector3<f64>,
        trust: [f64; N_LEGS],
    ) {
        let r_ob = *self.attitude.rotation();
        let g_o = Vector3::new(0.0, 0.0, -self.params.gravity);
        let e = &mut self.est;
        e.t = t;
        e.rotation_o = r_ob;
        e.trust = trust;
        e.gyro_bias = *self.attitude.bias();
        let omega = self.attitude.omega(gyro);
        if let Some(run) = &self.run {
            e.feet_o = core::array::from_fn(|leg| run.axes * run.kf.foot(leg));
        }
        let (axes, p_o, v_o, d, ready) = match &self.run {
            Some(run) => (
                run.axes,
                run.axes * run.kf.position(),
                run.axes * run.kf.velocity(),
                run.plane.offset(),
                run.plane.settled(),
            ),
            None => (Matrix3::identity(), Vector3::zeros(), Vector3::zeros(), 0.0, false),
        };
        e.running = self.run.is_some();
        e.ready = e.running && ready;
        e.slope_axes = axes;
        e.position_o = p_o;
        e.velocity_o = v_o;
        (e.gravity, e.slope) = gravity_in(&axes, &g_o);
        let p_s = axes.transpose() * p_o - Vector3::new(0.0, 0.0, d);
        e.height = p_s.z;
        let x = &mut e.x;
        for leg in 0..N_LEGS {
            layout::set_leg_q(x, leg, &qh[leg]);
            layout::set_leg_qd(x, leg, &qhd[leg]);
        }
        layout::set_rotation(x, &(axes.transpose() * r_ob));
        layout::set_position(x, &p_s);
        layout::set_omega(x, &omega);
        layout::set_velocity(x, &(axes.transpose() * v_o));
    }
}

/// Gravity `g_o` (O frame) in the slope axes `axes` (Ŝ frame, m/s²) and the slope θ̂ it gives
/// along Ŝ's x (rad): the angle between Ŝ's z and up.
fn gravity_in(axes: &Matrix3<f64>, g_o: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let g_s = axes.transpose() * g_o;
    (g_s, libm::atan2(-g_s.x, -g_s.z))
}
