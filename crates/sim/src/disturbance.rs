//! Disturbances and faults of the simulated world (TOML `[disturbances]`): what the world does
//! to the robot that its controller is not told — pushes on the torso, a plant that differs from
//! the controller's model, a low-friction patch, thrusters and motors that deliver less, later
//! or elsewhere than commanded, and an MPC computer that is late or misses ticks.
//!
//! Everything here is seeded and deterministic. An empty `[disturbances]` is the nominal world,
//! bit for bit: [`Disturbances::is_nominal`] lets the closed loop skip every hook.
//!
//! Where each acts:
//! - **pushes** — an external force `impulse / duration` on the torso COM for `duration_s`,
//!   direction in the plant frame S (x up the slope, z out of the surface),
//!   [`Plant::set_external_force`]; with [`PushJitter`] each seed moves the push in time and
//!   turns it about the surface normal;
//! - **model** ([`ModelError`]) — the plant's torso mass, inertia and COM, a payload, the leg
//!   masses ([`Plant::with_model`]); the controller keeps the nominal model;
//! - **friction patch** ([`FrictionPatch`]) — a stretch of the terrain with its own μ
//!   ([`crate::Terrain::with_friction_patch`]); the plant's global μ and the planner's μ_plan
//!   are the scenario's `mu` and `mu_plan`;
//! - **thrust** ([`ThrustFault`]) and **motors** ([`MotorFault`]) — an actuator model between
//!   the command and the plant input ([`Disturbances::actuate`]);
//! - **timing** ([`TimingFault`]) — extra computational delay, tick jitter and dropped ticks of
//!   the MPC: configured here, applied by the closed loop (`wair`), which owns the MPC;
//! - sensing: the noise and bias multipliers are `[sensors] noise_scale` and `bias_scale`
//!   ([`crate::SensorConfig`]).
use crate::error::{check_range, SimError};
use crate::noise::Gaussian;
use crate::plant::{Plant, PlantInput};
use hrom::{Params, N_LEGS};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Direction of a push in the plant frame S.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PushDirection {
    /// −x of S: down the slope.
    #[default]
    DownSlope,
    /// +x of S: up the slope.
    UpSlope,
    /// +y of S: sideways, to the robot's left.
    Lateral,
    /// −z of S: into the surface.
    IntoSurface,
    /// +z of S: off the surface.
    OffSurface,
}

impl PushDirection {
    /// Unit vector in S.
    pub fn unit(self) -> Vector3<f64> {
        match self {
            PushDirection::DownSlope => -Vector3::x(),
            PushDirection::UpSlope => Vector3::x(),
            PushDirection::Lateral => Vector3::y(),
            PushDirection::IntoSurface => -Vector3::z(),
            PushDirection::OffSurface => Vector3::z(),
        }
    }
}

/// One push on the torso: a constant force `impulse_ns / duration_s` at the COM.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Push {
    /// Impulse (N·s). Range [0, 100]. Default 1.
    pub impulse_ns: f64,
    /// Direction in S. Default `down_slope`.
    pub direction: PushDirection,
    /// Start (s after release). Range [0, 600]. Default 3.
    pub t_s: f64,
    /// Duration (s); rounded to physics steps. Range [1e-3, 5]. Default 0.1.
    pub duration_s: f64,
}

impl Default for Push {
    fn default() -> Self {
        Self { impulse_ns: 1.0, direction: PushDirection::DownSlope, t_s: 3.0, duration_s: 0.1 }
    }
}

/// Seeded jitter of every push: each run's seed draws its own offsets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct PushJitter {
    /// Start time moved by a uniform draw in ±`time_s` (s). Range [0, 10]. Default 0.
    pub time_s: f64,
    /// Direction turned about the surface normal by a uniform draw in ±`direction_deg` (deg;
    /// no effect on pushes along the normal). Range [0, 180]. Default 0.
    pub direction_deg: f64,
}

/// The plant differs from the controller's model. Defaults: none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelError {
    /// Torso mass × this (–). Range [0.2, 5]. Default 1.
    pub torso_mass_scale: f64,
    /// Torso inertia × this (–). Range [0.2, 5]. Default 1.
    pub torso_inertia_scale: f64,
    /// The torso's COM moved by this from where the model puts it, body frame (m). Each entry in
    /// [−0.1, 0.1]. Default 0.
    pub com_offset_m: [f64; 3],
    /// A payload, a point mass on the torso (kg). Range [0, 5]. Default 0.
    pub payload_kg: f64,
    /// Where the payload sits, body frame from the model's COM (m). Each entry in [−0.3, 0.3].
    /// Default 0.
    pub payload_offset_m: [f64; 3],
    /// Hip link, thigh and shin masses × this (–). Range [0.2, 5]. Default 1.
    pub leg_mass_scale: f64,
}

impl Default for ModelError {
    fn default() -> Self {
        Self {
            torso_mass_scale: 1.0,
            torso_inertia_scale: 1.0,
            com_offset_m: [0.0; 3],
            payload_kg: 0.0,
            payload_offset_m: [0.0; 3],
            leg_mass_scale: 1.0,
        }
    }
}

impl ModelError {
    /// Whether the plant is the model.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// The plant's true parameters from the model's `nominal`: torso mass (payload included),
    /// inertia (about the torso's own COM, payload excluded: see [`Self::torso_mass_properties`])
    /// and link masses scaled. Geometry (hips, COM offset of the model) unchanged.
    pub fn apply(&self, nominal: &Params) -> Params {
        if self.is_none() {
            return *nominal;
        }
        let mut p = *nominal;
        p.torso_mass = nominal.torso_mass * self.torso_mass_scale + self.payload_kg;
        p.inertia = nominal.inertia * self.torso_inertia_scale;
        p.link_mass = nominal.link_mass.map(|m| m * self.leg_mass_scale);
        p.mass = p.torso_mass + 4.0 * p.link_mass.iter().sum::<f64>();
        p
    }

    /// The torso's mass properties in its body frame, whose origin stays at the model's COM:
    /// the scaled torso with its COM at `com_offset_m`, plus the payload as a point mass at
    /// `payload_offset_m` — total mass, COM `c` (m, body frame) and the inertia matrix about `c`
    /// (kg·m²).
    pub fn torso_mass_properties(&self, nominal: &Params) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let m_t = nominal.torso_mass * self.torso_mass_scale;
        let c_t = Vector3::from(self.com_offset_m);
        let i_t = Matrix3::from_diagonal(&(nominal.inertia * self.torso_inertia_scale));
        let (m_p, c_p) = (self.payload_kg, Vector3::from(self.payload_offset_m));
        let m = m_t + m_p;
        let c = (c_t * m_t + c_p * m_p) / m;
        // parallel axis: I_c = Σ I_i + m_i (|d|² 1 − d dᵀ), d = c_i − c
        let shift = |mass: f64, d: Vector3<f64>| (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * mass;
        let inertia = i_t + shift(m_t, c_t - c) + shift(m_p, c_p - c);
        (m, c, inertia)
    }

    fn validate(&self) -> Result<(), SimError> {
        let f = "[0.2, 5]";
        check_range("disturbances.model.torso_mass_scale", self.torso_mass_scale, 0.2, 5.0, f)?;
        check_range("disturbances.model.torso_inertia_scale", self.torso_inertia_scale, 0.2, 5.0, f)?;
        check_range("disturbances.model.leg_mass_scale", self.leg_mass_scale, 0.2, 5.0, f)?;
        check_range("disturbances.model.payload_kg", self.payload_kg, 0.0, 5.0, "[0, 5] kg")?;
        for v in self.com_offset_m {
            check_range("disturbances.model.com_offset_m", v, -0.1, 0.1, "[-0.1, 0.1] m per axis")?;
        }
        for v in self.payload_offset_m {
            check_range("disturbances.model.payload_offset_m", v, -0.3, 0.3, "[-0.3, 0.3] m per axis")?;
        }
        Ok(())
    }
}

/// A stretch of the terrain with its own friction coefficient, across the full width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrictionPatch {
    /// Friction coefficient on the patch (–). Range (0, 10]. Default 0.4.
    pub mu: f64,
    /// Start, arc length along the terrain from the robot's start point (m). Range [0, 100].
    /// Default 0.6.
    pub start_m: f64,
    /// Length along the terrain (m). Range (0, 100]. Default 0.3.
    pub length_m: f64,
}

impl Default for FrictionPatch {
    fn default() -> Self {
        Self { mu: 0.4, start_m: 0.6, length_m: 0.3 }
    }
}

/// The propulsion unit delivers less, later or elsewhere than commanded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThrustFault {
    /// Share of the thrust limit still available from `fault_t_s` on (–): one of four fans out
    /// 0.75, two 0.5. Range [0, 1]. Default 1.
    pub capacity: f64,
    /// Time of the capacity loss (s after release). Range [0, 600]. Default 0.
    pub fault_t_s: f64,
    /// The fault is reported to the controller (the fans' ESC telemetry) at `fault_t_s`.
    /// Default true.
    pub reported: bool,
    /// First-order lag of the delivered thrust behind the command, time constant (s; ducted
    /// fans spin up in tens of ms). Range [0, 1]. Default 0.
    pub lag_s: f64,
    /// The thrust vector turned about the body's y axis by this against the command (deg;
    /// positive turns body x towards body −z). Range [−45, 45]. Default 0.
    pub direction_error_deg: f64,
}

impl Default for ThrustFault {
    fn default() -> Self {
        Self { capacity: 1.0, fault_t_s: 0.0, reported: true, lag_s: 0.0, direction_error_deg: 0.0 }
    }
}

/// One joint's torque scaled (a weak or damaged motor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointScale {
    /// Leg (0 FR, 1 FL, 2 HR, 3 HL). Default 2 (HR, the hardest-working on a slope).
    pub leg: usize,
    /// Joint (0 frontal hip, 1 sagittal hip, 2 knee). Default 2.
    pub joint: usize,
    /// Delivered torque × this (–). Range [0, 2]. Default 1.
    pub scale: f64,
}

impl Default for JointScale {
    fn default() -> Self {
        Self { leg: 2, joint: 2, scale: 1.0 }
    }
}

/// The leg motors deliver less or later than commanded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct MotorFault {
    /// Derated torque limit of every joint (N·m); `None`: the plant's `torque_max`. Range
    /// (0, 1e3].
    pub torque_limit_nm: Option<f64>,
    /// One joint's torque scaled. Default none.
    pub joint: Option<JointScale>,
    /// First-order lag of every joint torque behind its command, time constant (s; the motors'
    /// torque bandwidth `1 / (2π lag_s)`). Range [0, 1]. Default 0.
    pub lag_s: f64,
}

/// The MPC's computer is late or misses ticks (applied by the closed loop).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct TimingFault {
    /// Extra computational delay of every plan on top of the closed loop's own (s; rounded to
    /// physics steps; one MPC tick at 50 Hz is 0.02). Range [0, 1]. Default 0.
    pub extra_delay_s: f64,
    /// Each plan is late by a further uniform draw in [0, `tick_jitter_s`] (s). Range [0, 1].
    /// Default 0.
    pub tick_jitter_s: f64,
    /// Share of MPC ticks whose plan never arrives (the legs keep the last plan) (–). Range
    /// [0, 0.9]. Default 0.
    pub drop_rate: f64,
}

impl TimingFault {
    /// Whether plans arrive as the closed loop schedules them.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }
}

/// TOML `[disturbances]`: see the module docs. Empty (default): the nominal world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// Pushes on the torso (`[[disturbances.pushes]]`).
    pub pushes: Vec<Push>,
    /// Seeded jitter of the pushes.
    pub push_jitter: PushJitter,
    /// The plant's model error.
    pub model: ModelError,
    /// A low- (or high-) friction patch of the terrain.
    pub friction_patch: Option<FrictionPatch>,
    /// Thrust faults.
    pub thrust: ThrustFault,
    /// Motor faults.
    pub motors: MotorFault,
    /// MPC timing faults.
    pub timing: TimingFault,
}

impl DisturbanceConfig {
    /// Whether nothing is disturbed (a push jitter without pushes disturbs nothing).
    pub fn is_nominal(&self) -> bool {
        let jitter = if self.pushes.is_empty() { PushJitter::default() } else { self.push_jitter };
        Self { push_jitter: jitter, ..self.clone() } == Self::default()
    }

    /// Checks every field; the error names it (`disturbances.pushes[1].impulse_ns`, …).
    pub fn validate(&self) -> Result<(), SimError> {
        for (index, p) in self.pushes.iter().enumerate() {
            let item = |field, value, min, max, range| {
                if value >= min && value <= max {
                    Ok(())
                } else {
                    Err(SimError::ListItem { list: "disturbances.pushes", index, field, value, range })
                }
            };
            item("impulse_ns", p.impulse_ns, 0.0, 100.0, "[0, 100] N·s")?;
            item("t_s", p.t_s, 0.0, 600.0, "[0, 600] s")?;
            item("duration_s", p.duration_s, 1e-3, 5.0, "[1e-3, 5] s")?;
        }
        let j = &self.push_jitter;
        check_range("disturbances.push_jitter.time_s", j.time_s, 0.0, 10.0, "[0, 10] s")?;
        check_range("disturbances.push_jitter.direction_deg", j.direction_deg, 0.0, 180.0, "[0, 180] deg")?;
        self.model.validate()?;
        if let Some(p) = &self.friction_patch {
            if !(p.mu > 0.0 && p.mu <= 10.0) {
                return Err(SimError::Config {
                    field: "disturbances.friction_patch.mu",
                    value: p.mu,
                    range: "(0, 10]",
                });
            }
            check_range("disturbances.friction_patch.start_m", p.start_m, 0.0, 100.0, "[0, 100] m")?;
            if !(p.length_m > 0.0 && p.length_m <= 100.0) {
                return Err(SimError::Config {
                    field: "disturbances.friction_patch.length_m",
                    value: p.length_m,
                    range: "(0, 100] m",
                });
            }
        }
        let t = &self.thrust;
        check_range("disturbances.thrust.capacity", t.capacity, 0.0, 1.0, "[0, 1] (share of the limit)")?;
        check_range("disturbances.thrust.fault_t_s", t.fault_t_s, 0.0, 600.0, "[0, 600] s")?;
        check_range("disturbances.thrust.lag_s", t.lag_s, 0.0, 1.0, "[0, 1] s")?;
        check_range(
            "disturbances.thrust.direction_error_deg",
            t.direction_error_deg,
            -45.0,
            45.0,
            "[-45, 45] deg",
        )?;
        let m = &self.motors;
        if let Some(l) = m.torque_limit_nm {
            if !(l > 0.0 && l <= 1e3) {
                return Err(SimError::Config {
                    field: "disturbances.motors.torque_limit_nm",
                    value: l,
                    range: "(0, 1e3] N·m",
                });
            }
        }
        if let Some(js) = &m.joint {
            check_range("disturbances.motors.joint.leg", js.leg as f64, 0.0, 3.0, "0 FR, 1 FL, 2 HR, 3 HL")?;
            check_range(
                "disturbances.motors.joint.joint",
                js.joint as f64,
                0.0,
                2.0,
                "0 frontal, 1 sagittal, 2 knee",
            )?;
            check_range("disturbances.motors.joint.scale", js.scale, 0.0, 2.0, "[0, 2]")?;
        }
        check_range("disturbances.motors.lag_s", m.lag_s, 0.0, 1.0, "[0, 1] s")?;
        let tm = &self.timing;
        check_range("disturbances.timing.extra_delay_s", tm.extra_delay_s, 0.0, 1.0, "[0, 1] s")?;
        check_range("disturbances.timing.tick_jitter_s", tm.tick_jitter_s, 0.0, 1.0, "[0, 1] s")?;
        check_range("disturbances.timing.drop_rate", tm.drop_rate, 0.0, 0.9, "[0, 0.9]")?;
        Ok(())
    }
}

/// Seed offset of the disturbance stream (kept apart from the sensors' and the MPC timing's).
const SEED_SALT: u64 = 0xD157_0A0B_5EED_0017;

/// A push resolved for one run: active on `[t0, t1)`, force in S (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedPush {
    /// Start (s).
    pub t0: f64,
    /// End (s).
    pub t1: f64,
    /// Force on the torso COM, S frame (N).
    pub force: Vector3<f64>,
}

/// The disturbances of one run: resolved pushes and the actuator model's state.
#[derive(Debug, Clone)]
pub struct Disturbances {
    cfg: DisturbanceConfig,
    pushes: Vec<ResolvedPush>,
    torque: [Vector3<f64>; N_LEGS],
    thrust_b: Vector3<f64>,
    started: bool,
    pushing: bool,
    thrust_dir: Matrix3<f64>,
}

/// `1 − exp(−dt/τ)`: the first-order lag's step factor (1 for τ = 0).
fn lag_factor(dt: f64, tau: f64) -> f64 {
    if tau > 0.0 {
        1.0 - (-dt / tau).exp()
    } else {
        1.0
    }
}

impl Disturbances {
    /// The disturbances of `cfg` for the run of `seed` (push jitter drawn here).
    pub fn new(cfg: &DisturbanceConfig, seed: u64) -> Result<Self, SimError> {
        cfg.validate()?;
        let mut rng = Gaussian::new(seed ^ SEED_SALT);
        let j = cfg.push_jitter;
        let pushes = cfg
            .pushes
            .iter()
            .map(|p| {
                // two draws per push whatever the jitter, so that one push's jitter does not
                // move another's
                let (u_t, u_d) = (2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0);
                let t0 = (p.t_s + j.time_s * u_t).max(0.0);
                let turn = hrom::so3::rot_z((j.direction_deg * u_d).to_radians());
                let force = turn * p.direction.unit() * (p.impulse_ns / p.duration_s);
                ResolvedPush { t0, t1: t0 + p.duration_s, force }
            })
            .collect();
        Ok(Self {
            cfg: cfg.clone(),
            pushes,
            torque: [Vector3::zeros(); N_LEGS],
            thrust_b: Vector3::zeros(),
            started: false,
            pushing: false,
            thrust_dir: hrom::so3::rot_y(cfg.thrust.direction_error_deg.to_radians()),
        })
    }

    /// Whether this world is the nominal one (no hook has anything to do).
    pub fn is_nominal(&self) -> bool {
        self.cfg.is_nominal()
    }

    /// The configuration.
    pub fn config(&self) -> &DisturbanceConfig {
        &self.cfg
    }

    /// The pushes as resolved for this run's seed.
    pub fn pushes(&self) -> &[ResolvedPush] {
        &self.pushes
    }

    /// The thrust capacity the propulsion unit reports at time `t` (s): `Some(capacity)` from
    /// `fault_t_s` on when the fault is `reported` and real, else `None`.
    pub fn reported_thrust_capacity(&self, t: f64) -> Option<f64> {
        let f = &self.cfg.thrust;
        (f.reported && f.capacity < 1.0 && t >= f.fault_t_s - 1e-12).then_some(f.capacity)
    }

    fn thrust_faulty(&self) -> bool {
        let f = &self.cfg.thrust;
        f.capacity < 1.0 || f.lag_s > 0.0 || f.direction_error_deg != 0.0
    }

    fn motors_faulty(&self) -> bool {
        self.cfg.motors != MotorFault::default()
    }

    /// The world's step: sets the push force on `plant` for the step starting now and returns
    /// what the actuators deliver for the command `cmd` — thrust turned by the direction error,
    /// lagged (in the body frame: the fans are fixed to the torso) and limited to the capacity
    /// left; torques scaled, limited to the derated limit and lagged. Without faults `cmd` is
    /// returned as it is.
    pub fn actuate(&mut self, plant: &mut Plant, cmd: &PlantInput) -> PlantInput {
        let t = plant.time();
        let dt = plant.dt();
        if !self.pushes.is_empty() {
            let active = |p: &&ResolvedPush| t >= p.t0 - 1e-9 && t < p.t1 - 1e-9;
            let f: Vector3<f64> = self.pushes.iter().filter(active).map(|p| p.force).sum();
            let on = f != Vector3::zeros();
            if on || self.pushing {
                plant.set_external_force(&f);
            }
            self.pushing = on;
        }
        let mut u = *cmd;
        let first = !self.started;
        self.started = true;
        if self.thrust_faulty() {
            let f = &self.cfg.thrust;
            let r = plant.measurement().rotation;
            let want = self.thrust_dir * (r.transpose() * cmd.thrust);
            // the fans start from the command at the first step (they were running at release)
            let a = if first { 1.0 } else { lag_factor(dt, f.lag_s) };
            self.thrust_b += (want - self.thrust_b) * a;
            let mut tb = self.thrust_b;
            if t >= f.fault_t_s - 1e-12 {
                let cap = f.capacity * plant.config().thrust_max;
                let n = tb.norm();
                if n > cap {
                    tb *= cap / n;
                }
            }
            u.thrust = r * tb;
        }
        if self.motors_faulty() {
            let m = &self.cfg.motors;
            let a = if first { 1.0 } else { lag_factor(dt, m.lag_s) };
            for leg in 0..N_LEGS {
                let mut want = cmd.torque[leg];
                if let Some(js) = m.joint.filter(|j| j.leg == leg) {
                    want[js.joint] *= js.scale;
                }
                if let Some(lim) = m.torque_limit_nm {
                    want = want.map(|v| v.clamp(-lim, lim));
                }
                self.torque[leg] += (want - self.torque[leg]) * a;
            }
            u.torque = self.torque;
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PlantConfig;

    #[test]
    fn empty_is_nominal_and_passes_commands_through() {
        let cfg: DisturbanceConfig = toml::from_str("").unwrap();
        assert!(cfg.is_nominal());
        // a jitter without pushes disturbs nothing; a push, with or without jitter, does
        let jitter: DisturbanceConfig =
            toml::from_str("push_jitter = { time_s = 0.25, direction_deg = 15.0 }").unwrap();
        assert!(jitter.is_nominal());
        let push: DisturbanceConfig =
            toml::from_str("pushes = [{ impulse_ns = 1.0, t_s = 1.0 }]\npush_jitter = { time_s = 0.25 }")
                .unwrap();
        assert!(!push.is_nominal());
        assert!(!DisturbanceConfig { push_jitter: PushJitter::default(), ..push }.is_nominal());
        let mut d = Disturbances::new(&cfg, 3).unwrap();
        let mut plant = Plant::new(PlantConfig { slope_deg: 30.0, ..Default::default() }).unwrap();
        let cmd = PlantInput { thrust: Vector3::new(1.0, 2.0, 3.0), ..Default::default() };
        let u = d.actuate(&mut plant, &cmd);
        assert_eq!(u, cmd);
        assert_eq!(d.reported_thrust_capacity(100.0), None);
    }

    #[test]
    fn bad_values_name_the_field() {
        let e = toml::from_str::<DisturbanceConfig>(
            "[[pushes]]\nimpulse_ns = 1.0\n[[pushes]]\nimpulse_ns = -2.0\n",
        )
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("disturbances.pushes[1].impulse_ns") && e.contains("-2"), "{e}");
        let e = toml::from_str::<DisturbanceConfig>("[thrust]\ncapacity = 1.5\n")
            .unwrap()
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("disturbances.thrust.capacity"), "{e}");
        let e = toml::from_str::<DisturbanceConfig>("[model]\ntorso_mass_scale = 0.0\n").unwrap().validate();
        assert!(e.unwrap_err().to_string().contains("torso_mass_scale"));
        let e = toml::from_str::<DisturbanceConfig>("[thrust]\ncapacityy = 0.5\n").unwrap_err().to_string();
        assert!(e.contains("capacityy"), "{e}");
        let e = toml::from_str::<DisturbanceConfig>("[[pushes]]\ndirection = \"sideways\"\n").unwrap_err();
        assert!(e.to_string().contains("down_slope"), "{e}");
    }

    /// Thrust: capacity from the fault on, a first-order lag (63 % after τ), turned direction;
    /// torques: one joint scaled, the derated limit, the lag.
    #[test]
    fn actuator_faults_do_what_they_say() {
        let mut plant = Plant::new(PlantConfig::default()).unwrap();
        let cfg = DisturbanceConfig {
            thrust: ThrustFault { capacity: 0.5, fault_t_s: 0.0, lag_s: 0.03, ..Default::default() },
            motors: MotorFault {
                torque_limit_nm: Some(8.0),
                joint: Some(JointScale { leg: 1, joint: 0, scale: 0.5 }),
                lag_s: 0.0,
            },
            ..Default::default()
        };
        let mut d = Disturbances::new(&cfg, 0).unwrap();
        let mut cmd = PlantInput { thrust: Vector3::new(0.0, 0.0, 10.0), ..Default::default() };
        cmd.torque[0] = Vector3::new(9.0, -9.0, 1.0);
        cmd.torque[1] = Vector3::new(4.0, 0.0, 0.0);
        let u = d.actuate(&mut plant, &cmd);
        assert!((u.thrust - cmd.thrust).norm() < 1e-12, "the first step starts at the command");
        assert_eq!(u.torque[0], Vector3::new(8.0, -8.0, 1.0));
        assert_eq!(u.torque[1], Vector3::new(2.0, 0.0, 0.0));
        // a step to 30 N: after 30 ms (one τ) at 1 − e⁻¹ of the way
        cmd.thrust = Vector3::new(0.0, 0.0, 30.0);
        let mut u = cmd;
        for _ in 0..30 {
            u = d.actuate(&mut plant, &cmd);
        }
        let want = 10.0 + 20.0 * (1.0 - (-1.0f64).exp());
        assert!((u.thrust.z - want).abs() < 1e-9, "{} vs {want}", u.thrust.z);
        // capacity: 50 % of 78.48 N
        cmd.thrust = Vector3::new(0.0, 0.0, 70.0);
        for _ in 0..1000 {
            u = d.actuate(&mut plant, &cmd);
        }
        assert!((u.thrust.norm() - 39.24).abs() < 1e-9);
        assert_eq!(d.reported_thrust_capacity(0.0), Some(0.5));
        // direction error: 10° about body y
        let cfg = DisturbanceConfig {
            thrust: ThrustFault { direction_error_deg: 10.0, ..Default::default() },
            ..Default::default()
        };
        let mut d = Disturbances::new(&cfg, 0).unwrap();
        let u =
            d.actuate(&mut plant, &PlantInput { thrust: Vector3::new(0.0, 0.0, 10.0), ..Default::default() });
        assert!((u.thrust.z - 10.0 * 10f64.to_radians().cos()).abs() < 1e-9);
        assert!((u.thrust.norm() - 10.0).abs() < 1e-9);
    }

    /// A push is an impulse: force × duration, in its window only; the jitter is seeded.
    #[test]
    fn pushes_and_their_jitter() {
        let cfg = DisturbanceConfig {
            pushes: vec![Push {
                impulse_ns: 2.0,
                direction: PushDirection::Lateral,
                t_s: 1.0,
                duration_s: 0.1,
            }],
            push_jitter: PushJitter { time_s: 0.5, direction_deg: 20.0 },
            ..Default::default()
        };
        let a = Disturbances::new(&cfg, 1).unwrap();
        let b = Disturbances::new(&cfg, 1).unwrap();
        let c = Disturbances::new(&cfg, 2).unwrap();
        assert_eq!(a.pushes(), b.pushes());
        assert_ne!(a.pushes(), c.pushes());
        let p = a.pushes()[0];
        assert!((p.force.norm() * (p.t1 - p.t0) - 2.0).abs() < 1e-12);
        assert!((0.5..=1.5).contains(&p.t0));
        assert!(p.force.y.atan2(p.force.x).to_degrees() - 90.0 <= 20.0 + 1e-9);
    }

    /// The torso with a payload: mass, COM and inertia by the parallel-axis theorem.
    #[test]
    fn payload_mass_properties() {
        let p = Params::husky();
        let e = ModelError { payload_kg: 0.5, payload_offset_m: [0.05, 0.0, 0.0], ..Default::default() };
        let (m, c, i) = e.torso_mass_properties(&p);
        assert!((m - 5.5).abs() < 1e-12);
        assert!((c.x - 0.5 * 0.05 / 5.5).abs() < 1e-15);
        // about y: I_yy + 5 c² + 0.5 (0.05 − c)²
        let want = p.inertia.y + 5.0 * c.x * c.x + 0.5 * (0.05 - c.x).powi(2);
        assert!((i[(1, 1)] - want).abs() < 1e-12);
        assert!((i[(0, 0)] - p.inertia.x).abs() < 1e-15);
        assert_eq!(e.apply(&p).torso_mass, 5.5);
        assert!((e.apply(&p).mass - 6.82).abs() < 1e-12);
    }
}
