//! A closed-loop scenario: every field defaulted (the defaults are the 45° WAIR climb), TOML via
//! serde with unknown keys rejected, and `validate()` naming the field, the value and the range.
//!
//! The top-level fields are the single source of truth for the quantities that the plant, the
//! planner and the legs share (slope, friction, thrust, gait, speed, robot, seed). The nested
//! sections `[plant]`, `[mpc]` and `[leg_control]` hold the advanced settings of each crate; a
//! shared quantity set there to anything but its default is rejected rather than silently
//! overridden.
use crate::bounds;
use crate::error::{Range, RunError, SectionError};
use colloc::{GaitSchedule, MpcSettings};
use onboard::{EstimatorSettings, LegControllerConfig};
use serde::{Deserialize, Serialize};
use sim::{DisturbanceConfig, PlantConfig, Robot, SensorConfig, Terrain, TerrainConfig};
use std::path::PathBuf;

/// Gait of the scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GaitKind {
    /// Trot: period 0.5 s, duty 0.5, pairs {FR, HL}, {FL, HR} (DESIGN §3).
    #[default]
    Trot,
    /// Walking trot: the trot with duty 0.625 (both pairs down for 1/8 of the period at each
    /// switch); the trot-type gait that walks without thrust.
    #[serde(alias = "walking-trot")]
    WalkingTrot,
    /// Crawl: one leg in swing at a time, period 1.0 s, duty 0.75.
    Crawl,
}

impl GaitKind {
    /// The gait schedule.
    pub fn schedule(self) -> GaitSchedule {
        match self {
            GaitKind::Trot => GaitSchedule::trot(),
            GaitKind::WalkingTrot => GaitSchedule::walking_trot(),
            GaitKind::Crawl => GaitSchedule::crawl(),
        }
    }

    /// Every gait, in the order the CLI lists them.
    pub const ALL: [GaitKind; 3] = [GaitKind::Trot, GaitKind::WalkingTrot, GaitKind::Crawl];

    /// Stable snake-case name, as in the config, the summary and the CLI (`walking-trot` is
    /// accepted for `walking_trot` in both).
    pub fn as_str(self) -> &'static str {
        match self {
            GaitKind::Trot => "trot",
            GaitKind::WalkingTrot => "walking_trot",
            GaitKind::Crawl => "crawl",
        }
    }
}

/// What the controller knows of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// The onboard estimator on the sensor frames (IMU and encoders only, DESIGN §8): Husky's.
    #[default]
    Kf,
    /// The plant's true state in S and the true slope (plus `[plant.noise]` if set) — the
    /// comparison mode of earlier revisions.
    Truth,
    /// `truth` controls; the onboard estimator runs alongside on the sensor frames and is
    /// scored, its estimate unused — the estimator's accuracy without its feedback.
    Shadow,
}

impl Estimator {
    /// Name as in the config.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Kf => "kf",
            Estimator::Truth => "truth",
            Estimator::Shadow => "shadow",
        }
    }
}

/// Output files of a run. Paths default to `wair-<slope>deg.mcap` / `.summary.json` in the
/// working directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct OutputConfig {
    /// MCAP log path. Default `wair-<slope>deg.mcap`.
    pub mcap: Option<PathBuf>,
    /// Summary JSON path. Default `wair-<slope>deg.summary.json`.
    pub summary: Option<PathBuf>,
    /// Per-stance CSV path ([`crate::stances`]: every stance's foot, touchdown, slip and cone
    /// use). Default: none written. A sweep writes `<out>/<stem>.stances.csv` per run when it is
    /// set; a campaign writes none.
    pub stances: Option<PathBuf>,
    /// Write no MCAP log. Default false.
    pub no_log: bool,
    /// Rate of the 3D scene in the log (Hz). Default 25.
    pub scene_hz: Option<f64>,
    /// Rate of the plottable series in the log (Hz). Default 250.
    pub series_hz: Option<f64>,
}

impl OutputConfig {
    /// Scene rate (Hz).
    pub fn scene_hz(&self) -> f64 {
        self.scene_hz.unwrap_or(25.0)
    }
    /// Series rate (Hz).
    pub fn series_hz(&self) -> f64 {
        self.series_hz.unwrap_or(250.0)
    }
}

/// One closed-loop run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Slope angle θ (deg). Range [0, 180] (90 a wall, beyond an overhang). Default 45.
    pub slope_deg: f64,
    /// Gait. Default trot.
    pub gait: GaitKind,
    /// Distance to climb along the slope, COM displacement along x of S (m). Range (0, 100].
    /// Default 2.
    pub distance_m: f64,
    /// Time cap of the run (s). Range (0, 600]. Default 25.
    pub duration_s: f64,
    /// Commanded speed up the slope (m/s). Range [0, 1]. Default 0.15.
    pub speed_mps: f64,
    /// Friction coefficient of the plant's feet on the slope (–). Range (0, 10]. Default 1.0.
    pub mu: f64,
    /// Friction coefficient the planner assumes, μ_plan (–). Range (0, 10]. Default 0.7.
    pub mu_plan: f64,
    /// Thrusters on. Default true.
    pub thrust: bool,
    /// Stance lean λ ∈ [0, 1] (–), see [`colloc::Reference::lean`]: footholds move down the slope
    /// by `λ h tan θ` (limited by the legs' reach), under the COM's gravity line. Sets
    /// `[mpc.problem.reference] lean`, and with λ > 0 the plant starts in that stance at the
    /// reference height (unless `[plant.initial] leg` is set to anything but its default).
    /// Measured (README, Results): with thrust it needs less thrust, keeps the joints off their
    /// limit and the feet off the friction limit on every slope; without thrust it is what climbs
    /// to 38–40°. Default 1; 0 is the paper's stance (feet under the hips).
    pub lean: f64,
    /// Seed of the sensor noise (and of anything random). Range [0, 2⁶³ − 1]
    /// ([`bounds::SEED_MAX`]: TOML integers are signed 64-bit). Default 0.
    #[serde(deserialize_with = "seed")]
    pub seed: u64,
    /// What the controller knows: `kf` (the onboard estimator on IMU and encoder frames) or
    /// `truth` (the plant's true state and slope, for comparison). Default kf.
    pub estimator: Estimator,
    /// Start-up (`kf` mode): the robot is held still at its start posture for this long before
    /// its release at t = 0, while the estimator calibrates at rest and finds the ground (s).
    /// Range [0.3, 10]. Default 0.5.
    pub startup_hold_s: f64,
    /// MPC rate (Hz). Range [1, 1000], a divisor of the physics rate. Default 50.
    pub mpc_rate_hz: f64,
    /// Computational delay: a plan computed at MPC tick k reaches the legs at tick k+1.
    /// Default true.
    pub delay: bool,
    /// Mass budget: `husky` (6.32 kg) or `husky_hardware` (7.6 kg). Default husky.
    pub robot: Robot,
    /// Falls: the run stops if the torso tilts beyond this angle from the slope normal (deg).
    /// Default 60.
    pub fall_tilt_deg: f64,
    /// Falls: the run stops if the COM slides this far down the slope from its start (m).
    /// Default 0.3.
    pub fall_slide_m: f64,
    /// Output files.
    pub output: OutputConfig,
    /// Advanced plant settings (physics step, contact model, noise, initial pose).
    pub plant: PlantConfig,
    /// Advanced MPC settings (horizon, weights, SCP).
    pub mpc: MpcSettings,
    /// Gains of the low-level leg controller.
    pub leg_control: LegControllerConfig,
    /// The robot's sensors (`kf` mode): IMU and joint encoders.
    pub sensors: SensorConfig,
    /// The onboard estimator's settings (`kf` mode).
    pub estimation: EstimatorSettings,
    /// Terrain: planar segments `[angle_deg, length_m]` along the walking direction
    /// (`segments = [[0.0, 0.6], [45.0, 3.0]]`: 0.6 m flat, then 45°). Empty (default): the
    /// infinite slope of `slope_deg`. With segments, `slope_deg` is the first segment's angle and
    /// `distance_m` is measured along the surface.
    pub terrain: TerrainConfig,
    /// Disturbances and faults of the simulated world (pushes, model error, a friction patch,
    /// thrust, motors, MPC timing; [`sim::disturbance`]). Empty (default): none.
    pub disturbances: DisturbanceConfig,
    /// The controller's answers (`kf` mode): friction adaptation, thrust-fault limit
    /// ([`onboard::adapt`]).
    pub adaptation: onboard::AdaptSettings,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            slope_deg: 45.0,
            gait: GaitKind::Trot,
            distance_m: 2.0,
            duration_s: 25.0,
            speed_mps: 0.15,
            mu: 1.0,
            mu_plan: 0.7,
            thrust: true,
            lean: 1.0,
            seed: 0,
            estimator: Estimator::Kf,
            startup_hold_s: 0.5,
            mpc_rate_hz: 50.0,
            delay: true,
            robot: Robot::default(),
            fall_tilt_deg: 60.0,
            fall_slide_m: 0.3,
            output: OutputConfig::default(),
            plant: PlantConfig::default(),
            mpc: default_mpc(),
            leg_control: LegControllerConfig::default(),
            sensors: SensorConfig::default(),
            estimation: EstimatorSettings::default(),
            terrain: TerrainConfig::default(),
            disturbances: DisturbanceConfig::default(),
            adaptation: onboard::AdaptSettings::default(),
        }
    }
}

/// Bound on the planned normal force per foot (N). With the 10 N·m joint limit a foot cannot
/// push much harder: at r = 0.30 m the hip carries `‖f_t‖ r ≤ 0.7 · 40 · 0.3 ≈ 8.4 N·m` and the
/// knee ≈ 0.13 m × f_n ≈ 5.2 N·m. With the colloc default of 150 N the planner asks the 45° hind
/// feet for more than the motors deliver and the robot sags and slides (measured: slid 0.3 m in
/// 1.9 s); 35 N climbs 45° too but leaves too little for thrust-less walking (falls at 10°).
pub const GRF_MAX_N: f64 = 40.0;

/// The friction-cone margin across a convex edge (`[mpc.problem] transition_mu_scale`): every
/// cone at 0.8 μ_plan while a front foot's ground has turned forward of a hind foot's by more
/// than 10° (a crest, a slope that eases). Measured over seeds 0–31 (README, Terrain): the crest
/// 45° → flat within 1 cm of slip per stance in 17 of 32 runs against 0, 45° → 20° sliding more
/// than 5 cm in 5 against 14 (within 1 cm 9 against 13); one crest run of 32 falls (none
/// without). 0.65 makes 20° → 45° fall when applied at every transition; single slopes and
/// concave edges are untouched.
pub const CONVEX_EDGE_MU_SCALE: f64 = 0.8;

/// colloc's MPC settings with the normal-force bound [`GRF_MAX_N`], each foot's friction cone
/// about its own ground (`local_cones`, fed by the estimator's foothold map: README, Terrain; the
/// colloc default keeps the planning frame's cone, which is the same plan when every normal is
/// the plane's) and the convex-edge margin [`CONVEX_EDGE_MU_SCALE`].
fn default_mpc() -> MpcSettings {
    let mut m = MpcSettings::default();
    m.problem.grf_max = GRF_MAX_N;
    m.problem.local_cones = true;
    m.problem.transition_mu_scale = CONVEX_EDGE_MU_SCALE;
    m
}

/// Recursively replaces the entries of `base` by those of `top` (tables merge, values replace):
/// how a scenario file lies over the defaults and a campaign's case and variant over its base.
pub fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Range of [`Scenario::slope_deg`] (deg).
pub const SLOPE_DEG: Range = Range { lo: 0.0, hi: 180.0, lo_open: false };
/// Range of [`Scenario::distance_m`] (m).
pub const DISTANCE_M: Range = Range { lo: 0.0, hi: 100.0, lo_open: true };
/// Range of [`Scenario::duration_s`] (s): with the rates, what bounds a run's time.
pub const DURATION_S: Range = Range { lo: 0.0, hi: 600.0, lo_open: true };
/// Range of [`Scenario::mpc_rate_hz`] (Hz).
pub const MPC_RATE_HZ: Range = Range { lo: 1.0, hi: 1000.0, lo_open: false };
/// Range of the log rates [`OutputConfig::scene_hz`], [`OutputConfig::series_hz`] (Hz).
pub const LOG_RATE_HZ: Range = Range { lo: 0.0, hi: 1000.0, lo_open: true };

/// `seed` from TOML: an integer in [0, [`bounds::SEED_MAX`]], refused in the parse (so that the
/// error has the file's line) rather than later.
fn seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    let v = u64::deserialize(d)?;
    if v > bounds::SEED_MAX {
        return Err(serde::de::Error::custom(format!(
            "{v} is above {} ({})",
            bounds::SEED_MAX,
            bounds::SEED_WHY
        )));
    }
    Ok(v)
}

fn range(field: &'static str, value: f64, range: Range) -> Result<(), RunError> {
    if range.contains(value) {
        Ok(())
    } else {
        Err(RunError::OutOfRange { field, value, range })
    }
}

/// `[lo, hi]` / `(lo, hi]`.
const fn closed(lo: f64, hi: f64) -> Range {
    Range { lo, hi, lo_open: false }
}

const fn open(lo: f64, hi: f64) -> Range {
    Range { lo, hi, lo_open: true }
}

impl Scenario {
    /// Parses a TOML scenario; unknown keys, bad types and overflows are errors naming the key
    /// and the line ([`RunError::Toml`]).
    ///
    /// The file is laid over the full default scenario, so a partial nested table keeps the
    /// defaults of its place: `[mpc.problem]` with one key keeps the MPC's horizon and GRF bound,
    /// not those of the open-loop planner that `ProblemSettings::default()` describes.
    pub fn from_toml(text: &str) -> Result<Self, RunError> {
        crate::scenario_file::parse(text, None)
    }

    /// Reads a TOML scenario file ([`Self::from_toml`]; errors name the file too).
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, RunError> {
        crate::scenario_file::load(path.as_ref())
    }

    /// The full default scenario as TOML.
    pub fn default_toml() -> String {
        toml::to_string_pretty(&Self::default()).unwrap_or_default()
    }

    /// [`Self::default_toml`] with the bounds on the sizes that drive memory and time
    /// ([`crate::bounds`]) and the time-driving ranges as trailing comments.
    pub fn default_toml_annotated() -> String {
        crate::scenario_file::annotated_default()
    }

    /// Default log path: `wair-<slope>deg.mcap`.
    pub fn mcap_path(&self) -> Option<PathBuf> {
        if self.output.no_log {
            return None;
        }
        Some(self.output.mcap.clone().unwrap_or_else(|| PathBuf::from(format!("{}.mcap", self.stem()))))
    }

    /// Default summary path: `wair-<slope>deg.summary.json`.
    pub fn summary_path(&self) -> PathBuf {
        self.output.summary.clone().unwrap_or_else(|| PathBuf::from(format!("{}.summary.json", self.stem())))
    }

    /// `wair-45deg`, `wair-12.5deg`; with a terrain its angles, `wair-0deg-45deg`, a downhill
    /// one with `m` for its sign (`wair-m10deg-0deg`: a leading `-` would read as an option).
    pub fn stem(&self) -> String {
        if self.terrain.segments.is_empty() {
            format!("wair-{}deg", self.slope_deg)
        } else {
            let a: Vec<String> = self
                .terrain
                .segments
                .iter()
                .map(|s| if s[0] < 0.0 { format!("m{}deg", -s[0]) } else { format!("{}deg", s[0]) })
                .collect();
            format!("wair-{}", a.join("-"))
        }
    }

    /// What the robot walks on, for titles: `45° slope`, or the terrain's segments
    /// `terrain 0°/0.6 m, 45°/3 m`.
    pub fn ground_title(&self) -> String {
        if self.terrain.segments.is_empty() {
            format!("{}° slope", self.slope_deg)
        } else {
            let a: Vec<String> =
                self.terrain.segments.iter().map(|s| format!("{}°/{} m", s[0], s[1])).collect();
            format!("terrain {}", a.join(", "))
        }
    }

    /// The slope the robot starts on (deg): the first segment's with a terrain, else `slope_deg`.
    pub fn start_slope_deg(&self) -> f64 {
        self.terrain.segments.first().map_or(self.slope_deg, |s| s[0])
    }

    /// The terrain: the configured profile, or the infinite slope of `slope_deg`.
    pub fn terrain(&self) -> Result<Terrain, RunError> {
        let t = if self.terrain.segments.is_empty() {
            Terrain::single(self.slope_deg)
        } else {
            Terrain::from_segments(&self.terrain.segments)?
        };
        match &self.disturbances.friction_patch {
            Some(p) => Ok(t.with_friction_patch(p.start_m, p.length_m, p.mu)?),
            None => Ok(t),
        }
    }

    /// The parameters the controller (estimator, legs, MPC) is built from: the nominal robot
    /// of [`Self::plant_config`], whatever `[disturbances.model]` does to the plant.
    pub fn nominal_params(&self) -> hrom::Params {
        self.plant_config().params()
    }

    /// Physics steps per MPC period.
    pub fn steps_per_mpc(&self) -> usize {
        (1.0 / (self.mpc_rate_hz * self.plant_config().dt)).round().max(1.0) as usize
    }

    /// The plant configuration with the shared quantities filled in.
    pub fn plant_config(&self) -> PlantConfig {
        let mut p = self.plant;
        p.slope_deg = self.start_slope_deg();
        p.mu = self.mu;
        p.robot = self.robot;
        p.noise.seed = self.seed;
        if self.lean > 0.0 && p.initial.leg == PlantConfig::default().initial.leg {
            p.initial.leg = self.leaned_stance(&p.robot.params());
        }
        p
    }

    /// The HROM leg coordinates `(φ, γ, r)` of the leaned stance at the reference height
    /// ([`colloc::Reference::leaned_posture`]).
    fn leaned_stance(&self, params: &hrom::Params) -> [f64; 3] {
        let mut rf = self.mpc.problem.reference;
        rf.lean = self.lean;
        let [phi, _, r] = rf.leaned_posture(self.start_slope_deg().to_radians(), params);
        [phi, 0.0, r]
    }

    /// The onboard controller's settings for a plant with ball feet of `foot_radius` (m): the
    /// estimator, leg control, thrust, μ_plan and adaptation of the scenario, and the planner's
    /// stance lean and reference height told to the estimator (where it looks up a swinging
    /// foot's ground).
    pub fn onboard_settings(&self, foot_radius: f64) -> onboard::OnboardSettings {
        let mut estimator = self.estimation;
        estimator.landing_lean = self.lean;
        estimator.landing_height_m = self.mpc.problem.reference.height;
        onboard::OnboardSettings {
            estimator,
            leg_control: self.leg_control,
            foot_radius,
            thrust: self.thrust,
            mu_plan: self.mu_plan,
            adaptation: self.adaptation,
            ..onboard::OnboardSettings::default()
        }
    }

    /// The MPC settings with the shared quantities filled in (`params` gives T_max).
    pub fn mpc_settings(&self, params: &hrom::Params) -> MpcSettings {
        let mut m = self.mpc;
        m.problem.mu = self.mu_plan;
        m.problem.thrust_max = if self.thrust { params.thrust_max } else { 0.0 };
        let apex = m.problem.gait.swing_apex;
        m.problem.gait = self.gait.schedule();
        m.problem.gait.swing_apex = apex;
        m.problem.reference.speed = self.speed_mps;
        m.problem.reference.lean = self.lean;
        m
    }

    /// Checks every field; the error names the field, the value and the allowed range.
    pub fn validate(&self) -> Result<(), RunError> {
        range("slope_deg", self.slope_deg, SLOPE_DEG)?;
        if let Some(first) = self.terrain.segments.first() {
            if self.slope_deg != Self::default().slope_deg && self.slope_deg != first[0] {
                return Err(RunError::SlopeConflictsWithTerrain {
                    slope_deg: self.slope_deg,
                    first_deg: first[0],
                });
            }
        }
        self.terrain().map_err(|e| match e {
            RunError::Plant(e) => RunError::Section { section: "terrain", source: e.into() },
            other => other,
        })?;
        range("distance_m", self.distance_m, DISTANCE_M)?;
        range("duration_s", self.duration_s, DURATION_S)?;
        range("speed_mps", self.speed_mps, closed(0.0, 1.0))?;
        range("mu", self.mu, open(0.0, 10.0))?;
        range("mu_plan", self.mu_plan, open(0.0, 10.0))?;
        range("lean", self.lean, closed(0.0, 1.0))?;
        if self.seed > bounds::SEED_MAX {
            return Err(RunError::TooLarge {
                field: "seed",
                value: self.seed,
                max: bounds::SEED_MAX,
                why: bounds::SEED_WHY,
            });
        }
        range("mpc_rate_hz", self.mpc_rate_hz, MPC_RATE_HZ)?;
        range("fall_tilt_deg", self.fall_tilt_deg, open(0.0, 180.0))?;
        range("fall_slide_m", self.fall_slide_m, open(0.0, 100.0))?;
        range("startup_hold_s", self.startup_hold_s, closed(0.3, 10.0))?;
        range("output.scene_hz", self.output.scene_hz(), LOG_RATE_HZ)?;
        range("output.series_hz", self.output.series_hz(), LOG_RATE_HZ)?;
        // the summary states thrust as a share of the weight: no weightless worlds
        range("plant.gravity", self.plant.gravity, open(0.0, 100.0))?;
        // Shared quantities belong to the top level.
        let d = PlantConfig::default();
        let conflict = |field, top| Err(RunError::SetAtTopLevel { field, top });
        if self.plant.slope_deg != d.slope_deg {
            return conflict("plant.slope_deg", "slope_deg");
        }
        if self.plant.mu != d.mu {
            return conflict("plant.mu", "mu");
        }
        if self.plant.robot != d.robot {
            return conflict("plant.robot", "robot");
        }
        if self.plant.noise.seed != d.noise.seed {
            return conflict("plant.noise.seed", "seed");
        }
        let m = default_mpc();
        if self.mpc.problem.mu != m.problem.mu {
            return conflict("mpc.problem.mu", "mu_plan");
        }
        if self.mpc.problem.thrust_max != m.problem.thrust_max {
            return conflict("mpc.problem.thrust_max", "thrust");
        }
        if self.mpc.problem.reference.speed != m.problem.reference.speed {
            return conflict("mpc.problem.reference.speed", "speed_mps");
        }
        if self.mpc.problem.reference.lean != m.problem.reference.lean {
            return conflict("mpc.problem.reference.lean", "lean");
        }
        // the schedule comes from `gait`; only the swing apex is free
        let g = self.mpc.problem.gait;
        let same =
            |o: GaitSchedule| g.period == o.period && g.duty == o.duty && g.phase_offset == o.phase_offset;
        if !same(m.problem.gait) && !same(self.gait.schedule()) {
            return conflict("mpc.problem.gait (period, duty, phase_offset)", "gait");
        }
        // the MPC's settings first: with a lean, the plant's start posture derives from them
        let section = |section, source: SectionError| RunError::Section { section, source };
        let mpc = self.mpc_settings(&self.robot.params());
        mpc.problem.validate().map_err(|e| section("mpc.problem", e.into()))?;
        mpc.validate().map_err(|e| section("mpc", e.into()))?;
        let plant = self.plant_config();
        plant.validate().map_err(|e| section("plant", e.into()))?;
        let physics_hz = 1.0 / plant.dt;
        let ratio = physics_hz / self.mpc_rate_hz;
        if (ratio - ratio.round()).abs() > 1e-9 {
            return Err(RunError::MpcRateNotDivisor { mpc_rate_hz: self.mpc_rate_hz, physics_hz });
        }
        self.leg_control.validate().map_err(|e| section("leg_control", e.into()))?;
        self.sensors.validate().map_err(|e| section("sensors", e.into()))?;
        self.estimation.validate().map_err(|e| section("estimation", e.into()))?;
        self.disturbances.validate().map_err(|e| section("disturbances", e.into()))?;
        self.adaptation.validate().map_err(|e| section("adaptation", e.into()))?;
        if self.estimator != Estimator::Truth && self.plant.noise.is_active() {
            return Err(RunError::NoiseWithoutTruth);
        }
        if self.estimator != Estimator::Truth {
            // the estimator runs (kf, shadow): it must accept what the sensors can read (they
            // saturate at their ranges; encoders within the joint ranges) ...
            let lim = &self.estimation.frame_limits;
            let jr = &plant.joint_ranges;
            let joints =
                [jr.frontal, jr.sagittal, jr.knee].iter().flatten().fold(0.0f64, |m, q| m.max(q.abs()));
            for (field, value, sensor, needed) in [
                (
                    "estimation.frame_limits.gyro_range",
                    lim.gyro_range,
                    "sensors.gyro_range",
                    self.sensors.gyro_range,
                ),
                (
                    "estimation.frame_limits.accel_range",
                    lim.accel_range,
                    "sensors.accel_range",
                    self.sensors.accel_range,
                ),
                (
                    "estimation.frame_limits.joint_range",
                    lim.joint_range,
                    "the largest |plant.joint_ranges|",
                    joints,
                ),
            ] {
                if value < needed {
                    return Err(RunError::RejectsSensorFrames { field, value, sensor, needed });
                }
            }
            // ... and, held still, be ready by the release
            let needed_s = self.estimation.settle_s() + 2.0 * plant.dt;
            if self.startup_hold_s < needed_s {
                return Err(RunError::StartupTooShort { hold_s: self.startup_hold_s, needed_s });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_stems_and_titles_name_the_ground() {
        let mut s = Scenario::default();
        assert_eq!((s.stem().as_str(), s.ground_title().as_str()), ("wair-45deg", "45° slope"));
        s.terrain.segments = vec![[-10.0, 0.6], [0.0, 2.0], [12.5, 1.0]];
        assert_eq!(s.stem(), "wair-m10deg-0deg-12.5deg");
        assert_eq!(s.ground_title(), "terrain -10°/0.6 m, 0°/2 m, 12.5°/1 m");
        assert_eq!(s.summary_path(), PathBuf::from("wair-m10deg-0deg-12.5deg.summary.json"));
    }

    #[test]
    fn partial_nested_tables_keep_their_context_defaults() {
        let s = Scenario::from_toml("[mpc.problem.reference]\nheight = 0.25\n").unwrap();
        let mut want = Scenario::default();
        want.mpc.problem.reference.height = 0.25;
        assert_eq!(s, want);
        let s = Scenario::from_toml("slope_deg = 30.0\n[mpc.scp]\nqp_tol = 1e-4\n").unwrap();
        assert_eq!(s.mpc.problem, Scenario::default().mpc.problem);
        assert_eq!(s.mpc.scp.max_iterations, Scenario::default().mpc.scp.max_iterations);
        assert_eq!((s.slope_deg, s.mpc.scp.qp_tol), (30.0, 1e-4));
        let e = Scenario::from_toml("[mpc.problem]\nknotz = 3\n").unwrap_err().to_string();
        assert!(e.contains("knotz"), "{e}");
        // a schedule field that `gait` owns is refused, not silently replaced
        let s = Scenario::from_toml("[mpc.problem.gait]\nperiod = 0.3\n").unwrap();
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("mpc.problem.gait"), "{e}");
        // spelling out the selected gait's own schedule is no conflict
        let s = Scenario::from_toml("gait = \"crawl\"\n[mpc.problem.gait]\nperiod = 1.0\nduty = [0.75, 0.75, 0.75, 0.75]\nphase_offset = [0.5, 0.0, 0.25, 0.75]\n").unwrap();
        s.validate().unwrap();
        assert_eq!(Scenario::from_toml("gait = \"walking-trot\"\n").unwrap().gait, GaitKind::WalkingTrot);
        // the names the CLI and the summary use are the config's
        for g in GaitKind::ALL {
            let toml = format!("gait = \"{}\"\n", g.as_str());
            assert_eq!(Scenario::from_toml(&toml).unwrap().gait, g);
        }
        let e = Scenario::from_toml("gait = \"gallop\"").unwrap_err().to_string();
        assert!(e.contains("gait") && e.contains("walking_trot"), "{e}");
    }

    #[test]
    fn default_round_trips_through_toml() {
        let text = Scenario::default_toml();
        let back = Scenario::from_toml(&text).unwrap();
        assert_eq!(back, Scenario::default());
        back.validate().unwrap();
        assert_eq!(Scenario::from_toml("").unwrap(), Scenario::default());
    }

    #[test]
    fn bad_values_name_the_field() {
        let e = Scenario::from_toml("slope_dge = 3").unwrap_err().to_string();
        assert!(e.contains("slope_dge"), "{e}");
        let s = Scenario { slope_deg: 200.0, ..Default::default() };
        assert!(s.validate().unwrap_err().to_string().contains("slope_deg"));
        let s = Scenario { mu: f64::NAN, ..Default::default() };
        assert!(s.validate().unwrap_err().to_string().contains("mu"));
        let mut s = Scenario::default();
        s.plant.gravity = -0.0;
        assert!(s.validate().unwrap_err().to_string().contains("plant.gravity = -0 is outside (0, 100]"));
        let s = Scenario { mpc_rate_hz: 300.0, ..Default::default() };
        assert!(s.validate().unwrap_err().to_string().contains("mpc_rate_hz"));
        let s = Scenario::from_toml("[plant]\nslope_deg = 30").unwrap();
        assert!(s.validate().unwrap_err().to_string().contains("plant.slope_deg"));
        // the MPC transcription: names listed for an unknown one; torque rows are the torso one's
        let e = Scenario::from_toml("[mpc.problem]\nformulation = \"fast\"").unwrap_err().to_string();
        assert!(e.contains("fast") && e.contains("torso") && e.contains("full"), "{e}");
        let e =
            Scenario::from_toml("[mpc.problem]\nformulation = \"full\"\njoint_torque_max = 5.0").unwrap_err();
        assert!(e.to_string().contains("joint_torque_max"), "{e}");
        let s = Scenario::from_toml("[mpc.problem.formulation.torso]\njoint_torque_max = -1.0").unwrap();
        assert!(s.validate().unwrap_err().to_string().contains("joint_torque_max"));
        let s = Scenario::from_toml("[mpc.problem]\nformulation = { torso = { joint_torque_max = 9.0 } }")
            .unwrap();
        assert_eq!(s.mpc.problem.formulation, colloc::Formulation::Torso { joint_torque_max: 9.0 });
        assert_eq!(Scenario::from_toml(&toml::to_string(&s).unwrap()).unwrap(), s);
        Scenario::from_toml("[mpc.problem]\nformulation = \"full\"").unwrap().validate().unwrap();
        let s = Scenario { lean: 1.5, ..Default::default() };
        assert!(s.validate().unwrap_err().to_string().contains("lean"));
        let s = Scenario::from_toml("[mpc.problem.reference]\nlean = 0.5").unwrap();
        assert!(s.validate().unwrap_err().to_string().contains("mpc.problem.reference.lean"));
        // with a lean, a bad reference height is named as such, not as the start posture it feeds
        let s = Scenario::from_toml("lean = 1.0\n[mpc.problem.reference]\nheight = -0.1").unwrap();
        assert!(s.validate().unwrap_err().to_string().contains("reference.height"));
    }

    /// The estimator's frame limits must accept every reading the sensors can deliver.
    #[test]
    fn frame_limits_accept_the_sensors_readings() {
        let mut s = Scenario::default();
        s.estimation.frame_limits.accel_range = 1.0;
        let e = s.validate().unwrap_err();
        assert!(matches!(e, RunError::RejectsSensorFrames { .. }) && e.is_input(), "{e:?}");
        assert!(e
            .to_string()
            .contains("estimation.frame_limits.accel_range = 1 is below sensors.accel_range = 235"));
        let mut s = Scenario::default();
        s.estimation.frame_limits.joint_range = 1.0;
        assert!(s.validate().unwrap_err().to_string().contains("joint_range = 1 is below"));
        let mut s = Scenario::default();
        s.sensors.gyro_range = 10.0;
        s.estimation.frame_limits.gyro_range = 10.0;
        s.validate().unwrap();
        s.estimator = Estimator::Truth;
        s.estimation.frame_limits.gyro_range = 1.0;
        s.validate().unwrap();
    }

    /// The start-up hold must cover the estimator's settling (calibration, the prior's fade): a
    /// slower prior is refused naming both fields; held as long as `validate` asks, the
    /// estimator is ready at the release and the run starts.
    #[test]
    fn startup_hold_covers_the_estimators_settling() {
        let mut s = Scenario::default();
        s.estimation.plane.prior_s = 0.58;
        let e = s.validate().unwrap_err();
        assert!(matches!(e, RunError::StartupTooShort { .. }) && e.is_input(), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains("startup_hold_s = 0.5") && msg.contains("estimation.plane.prior_s"), "{msg}");
        // the truth mode holds nothing
        Scenario { estimator: Estimator::Truth, ..s.clone() }.validate().unwrap();
        // twice the default prior (0.75 s to settle): 0.5 s is short, just long enough is accepted
        // and the run gets past its start-up
        s.estimation.plane.prior_s = 0.04;
        let needed = s.estimation.settle_s() + 2.0 * s.plant_config().dt;
        assert!((needed - (0.2 + 0.04 * (0.1f64 / 1e-7).ln() + 0.002)).abs() < 1e-12, "{needed}");
        assert!(matches!(s.validate(), Err(RunError::StartupTooShort { .. })));
        s.startup_hold_s = needed - 0.01;
        assert!(matches!(s.validate(), Err(RunError::StartupTooShort { .. })));
        s.startup_hold_s = needed;
        s.validate().unwrap();
        let dir = std::env::temp_dir().join(format!("wair-startup-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        s.duration_s = 0.05;
        s.output.no_log = true;
        s.output.summary = Some(dir.join("s.json"));
        let out = crate::run(&s, &crate::RunHooks::default()).unwrap();
        assert!(out.summary.sim_time_s > 0.0);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// `lean` reaches the planner and starts the plant in the leaned stance: feet `λ h tan θ`
    /// down the slope from under the hips, hip `h + z_hip` above them.
    #[test]
    fn lean_sets_footholds_and_start_posture() {
        let mut s = Scenario { slope_deg: 30.0, lean: 1.0, ..Default::default() };
        s.mpc.problem.reference.height = 0.20;
        s.validate().unwrap();
        let params = s.plant_config().robot.params();
        assert_eq!(s.mpc_settings(&params).problem.reference.lean, 1.0);
        let [phi, gamma, r] = s.plant_config().initial.leg;
        let shift = 0.20 * 30f64.to_radians().tan();
        let hip = 0.20 + params.hip_offset[0].z;
        // φ > 0: foot behind the hip (hrom::kinematics::foot_from_hip)
        assert!((r * phi.sin() - shift).abs() < 1e-12 && (r * phi.cos() - hip).abs() < 1e-12);
        assert_eq!(gamma, 0.0);
        // no lean, or an explicit start posture: the plant's own
        let paper = Scenario { lean: 0.0, ..Default::default() };
        assert_eq!(paper.plant_config().initial.leg, PlantConfig::default().initial.leg);
        s.plant.initial.leg = [0.1, 0.0, 0.3];
        assert_eq!(s.plant_config().initial.leg, [0.1, 0.0, 0.3]);
    }

    /// The shipped thrust-less recipe parses, validates and says what the README says.
    #[test]
    fn shipped_thrustless_config_is_valid() {
        let s = Scenario::from_toml(include_str!("../../../configs/thrustless.toml")).unwrap();
        s.validate().unwrap();
        assert!(!s.thrust);
        assert_eq!((s.gait, s.lean, s.mu_plan), (GaitKind::WalkingTrot, 1.0, 0.85));
        assert_eq!(s.mpc.problem.reference.height, 0.20);
        assert_eq!(s.leg_control.kd_stance, [0.3; 3]);
        assert!(s.estimation.plane.level_sideways);
    }
}
