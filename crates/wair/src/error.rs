//! Errors of the closed loop. Bad input names the field, the value and the allowed range (and,
//! from a TOML file, the file and the line); run-time failures name what failed.
use std::fmt;
use std::path::PathBuf;

/// What can stop a run before it starts or abort it: bad configuration, solver setup, plant
/// errors, output I/O. A fall or a failed QP is an outcome recorded in the [`crate::Summary`], not
/// an error. [`RunError::is_input`] tells bad input (the CLI's exit code 2) from the rest.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A scenario value outside its range.
    #[error("{field} = {value} is outside {range}")]
    OutOfRange {
        /// The field, dotted (`output.scene_hz`).
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range.
        range: Range,
    },
    /// A size above the bound this machine runs in bounded time and memory ([`crate::bounds`]).
    #[error("{field} = {value} is above {max} ({why})")]
    TooLarge {
        /// The field or flag.
        field: &'static str,
        /// The rejected value.
        value: u64,
        /// The largest value accepted.
        max: u64,
        /// What the bound protects, measured.
        why: &'static str,
    },
    /// A shared quantity set inside a section instead of at the top level.
    #[error("{field} is set by the top-level `{top}`; remove it from its section")]
    SetAtTopLevel {
        /// The field inside its section (`plant.mu`).
        field: &'static str,
        /// The top-level field that sets it (`mu`).
        top: &'static str,
    },
    /// The MPC rate does not divide the physics rate.
    #[error("mpc_rate_hz = {mpc_rate_hz} must divide the physics rate {physics_hz} Hz")]
    MpcRateNotDivisor {
        /// The requested MPC rate (Hz).
        mpc_rate_hz: f64,
        /// The plant's physics rate, 1 / `plant.dt` (Hz).
        physics_hz: f64,
    },
    /// The start-up hold is shorter than the onboard estimator needs at rest.
    #[error(
        "startup_hold_s = {hold_s} s is shorter than the estimator needs at rest, {needed_s:.3} s \
         (estimation.calibration_s, then the fade of the level prior: estimation.plane.prior_s × \
         ln(estimation.plane.prior_weight / 1e-7)); raise startup_hold_s (at most 10 s) or shorten those"
    )]
    StartupTooShort {
        /// `startup_hold_s` (s).
        hold_s: f64,
        /// What the estimator needs, [`onboard::EstimatorSettings::settle_s`] plus two steps (s).
        needed_s: f64,
    },
    /// The estimator's frame limits reject readings the robot's sensors deliver, at rest too.
    #[error(
        "{field} = {value} is below {sensor} = {needed}: the estimator would reject frames the \
         sensors deliver (a robot at rest too, which then never starts)"
    )]
    RejectsSensorFrames {
        /// The estimator's limit (`estimation.frame_limits.accel_range`).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What bounds the readings (`sensors.accel_range`, `plant.joint_ranges`).
        sensor: &'static str,
        /// The largest reading.
        needed: f64,
    },
    /// `slope_deg` set to something else than the terrain's first segment.
    #[error(
        "slope_deg = {slope_deg} conflicts with the terrain's first segment ({first_deg}°): with [terrain] \
         the robot starts on its first segment; remove slope_deg"
    )]
    SlopeConflictsWithTerrain {
        /// `slope_deg` (deg).
        slope_deg: f64,
        /// `terrain.segments[0][0]` (deg).
        first_deg: f64,
    },
    /// An estimator mode that needs the plant's true state where the controller has only the
    /// sensor frames (`wair-cli control`).
    #[error(
        "estimator = \"{estimator}\" needs the plant's state; behind `wair-cli control` the controller has \
         the sensor frames only (estimator = \"kf\")"
    )]
    NeedsSensorEstimator {
        /// The configured `estimator`.
        estimator: &'static str,
    },
    /// A campaign spec rejected (`crates/wair/src/campaign.rs`); the message names the field
    /// (`grid[1].cases`, `case "x" (variant "on", 45°): …`).
    #[error("{0}")]
    Campaign(String),
    /// `[disturbances]` with the plant driven through a pipe (`wair-cli drive`), which does not
    /// apply them.
    #[error(
        "disturbances: `drive` does not apply [disturbances] (pushes, model error, faults) yet; run \
         the scenario with `simulate` or `campaign`"
    )]
    DisturbancesNotRemote,
    /// White noise on the true state with an estimator that does not use the true state.
    #[error(
        "plant.noise (white noise on the true state) applies to estimator = \"truth\" only; with \
         estimator = \"kf\" (the default) or \"shadow\" the estimator sees the [sensors]"
    )]
    NoiseWithoutTruth,
    /// A section rejected by the crate that owns it; the crate's error names the field.
    #[error("{section}: {source}")]
    Section {
        /// The section, dotted (`mpc.problem`, `leg_control`).
        section: &'static str,
        /// The owning crate's error.
        #[source]
        source: SectionError,
    },
    /// The TOML text does not parse or does not fit the scenario (type, overflow, unknown key).
    #[error("{0}")]
    Toml(Box<TomlError>),
    /// A scenario file could not be read.
    #[error("{}: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The plant rejected a command or failed at run time.
    #[error("plant: {0}")]
    Plant(#[from] sim::SimError),
    /// The planner rejected the state estimate or its set-up.
    #[error("mpc: {0}")]
    Mpc(#[from] colloc::CollocError),
    /// The model rejected its parameters.
    #[error("model: {0}")]
    Model(#[from] hrom::HromError),
    /// The onboard controller rejected a frame or its set-up.
    #[error("onboard: {0}")]
    Onboard(#[from] onboard::OnboardError),
    /// The start-up did not give the controller what it needs to walk.
    #[error("start-up: {reason}")]
    StartUp {
        /// What went wrong.
        reason: &'static str,
    },
    /// The MPC worker thread stopped or was misused (a bug).
    #[error("MPC worker: {what}")]
    MpcWorker {
        /// What happened.
        what: &'static str,
    },
    /// A bug: state went missing or an internal encoding failed.
    #[error("internal error: {0}")]
    Internal(String),
    /// The link to a controller in another process failed ([`crate::remote`]).
    #[error("controller link: {0}")]
    Link(#[from] crate::remote::LinkError),
    /// Writing the log failed.
    #[error("log: {0}")]
    Log(#[from] wairlog::Error),
    /// Writing the summary failed (the error names the path).
    #[error("summary: {0}")]
    Summary(#[from] outfile::Error),
    /// Writing the per-stance CSV (`[output] stances`) failed (the error names the path).
    #[error("stances: {0}")]
    Stances(outfile::Error),
    /// A number of an output (the summary, a reply of `wair-cli control`) came out NaN or
    /// infinite; it is not written.
    #[error("non-finite output: {0}")]
    NonFinite(#[from] outfile::json::NonFinite),
}

impl RunError {
    /// Whether the error is the input's fault (a scenario value, file or flag): the CLI's exit
    /// code 2. Everything else is a run-time failure (exit code 1).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            RunError::OutOfRange { .. }
                | RunError::TooLarge { .. }
                | RunError::SetAtTopLevel { .. }
                | RunError::MpcRateNotDivisor { .. }
                | RunError::SlopeConflictsWithTerrain { .. }
                | RunError::NeedsSensorEstimator { .. }
                | RunError::NoiseWithoutTruth
                | RunError::Campaign(_)
                | RunError::DisturbancesNotRemote
                | RunError::StartupTooShort { .. }
                | RunError::RejectsSensorFrames { .. }
                | RunError::Section { .. }
                | RunError::Toml(_)
                | RunError::Read { .. }
        )
    }
}

/// A section's error, from the crate that validates it.
#[derive(Debug, thiserror::Error)]
pub enum SectionError {
    /// `[plant]`.
    #[error(transparent)]
    Plant(#[from] sim::SimError),
    /// `[mpc]`.
    #[error(transparent)]
    Mpc(#[from] colloc::CollocError),
    /// `[leg_control]`, `[estimation]`.
    #[error(transparent)]
    Onboard(#[from] onboard::OnboardError),
}

/// An allowed range of a scenario value: `[lo, hi]`, or `(lo, hi]` when `lo_open`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end (included).
    pub hi: f64,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
}

impl Range {
    /// Whether `v` is finite and inside.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && if self.lo_open { v > self.lo } else { v >= self.lo } && v <= self.hi
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.lo_open { "(" } else { "[" };
        write!(f, "{open}{}, {}]", self.lo, self.hi)
    }
}

/// Where and why a scenario's TOML was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct TomlError {
    /// The file, when the text came from one.
    pub file: Option<PathBuf>,
    /// The field, dotted (`mpc.problem.knots`), when the text parsed as TOML.
    pub field: Option<String>,
    /// Line and column (1-based) of the offending text, when known.
    pub at: Option<(usize, usize)>,
    /// What is wrong (the parser's message, in the scenario's words).
    pub message: String,
}

impl fmt::Display for TomlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, self.at) {
            (Some(file), Some((line, col))) => write!(f, "{}:{line}:{col}: ", file.display())?,
            (Some(file), None) => write!(f, "{}: ", file.display())?,
            (None, Some((line, col))) => write!(f, "line {line}, column {col}: ")?,
            (None, None) => {}
        }
        if let Some(field) = &self.field {
            write!(f, "`{field}`: ")?;
        }
        f.write_str(&self.message)
    }
}
