//! Errors of the plant layer. An outcome (the robot fell, a foot slipped) is not an error; an
//! `Err` means bad configuration, a bad command or a model call that could not be evaluated.
use hrom::HromError;

/// What went wrong in a `sim` call.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration value is outside its allowed range (or not finite).
    #[error("config field `{field}` = {value} is outside the allowed range {range}")]
    Config {
        /// Dotted name of the field, as written in the TOML config.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, human readable (e.g. `"[0, 180] deg"`).
        range: &'static str,
    },
    /// An entry of a configured list (`disturbances.pushes[i]`) is out of range.
    #[error("config field `{list}[{index}].{field}` = {value} is outside the allowed range {range}")]
    ListItem {
        /// Dotted name of the list.
        list: &'static str,
        /// Index of the entry.
        index: usize,
        /// Name of the field in the entry.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range.
        range: &'static str,
    },
    /// A command (torque, thrust, reference) contains NaN or infinity.
    #[error("non-finite value in command `{what}`")]
    NonFiniteCommand {
        /// Which command field was not finite.
        what: &'static str,
    },
    /// The simulated state became non-finite (the physics blew up).
    #[error("plant state became non-finite at t = {t} s")]
    NonFiniteState {
        /// Simulation time of the failure (s).
        t: f64,
    },
    /// A leg posture cannot be mapped between plant joints and HROM coordinates.
    #[error("leg {leg}: {reason}")]
    LegMapping {
        /// Leg index (0 FR, 1 FL, 2 HR, 3 HL).
        leg: usize,
        /// Why the mapping failed.
        reason: &'static str,
    },
    /// A terrain segment is out of range, or the profile folds back or crosses itself.
    #[error("terrain segment {segment}: `{field}` = {value} is not allowed: {range}")]
    Terrain {
        /// Segment index (0 = the first).
        segment: usize,
        /// `angle_deg`, `length_m` or `segments`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What is allowed.
        range: &'static str,
    },
    /// An error of the model crate.
    #[error(transparent)]
    Hrom(#[from] HromError),
}

/// Returns `Ok` if `v` lies in `[min, max]` and is finite, else [`SimError::Config`].
pub(crate) fn check_range(
    field: &'static str,
    v: f64,
    min: f64,
    max: f64,
    range: &'static str,
) -> Result<(), SimError> {
    if v.is_finite() && v >= min && v <= max {
        Ok(())
    } else {
        Err(SimError::Config { field, value: v, range })
    }
}

/// Returns `Ok` if every entry of `values` is finite, else [`SimError::NonFiniteCommand`].
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), SimError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(SimError::NonFiniteCommand { what })
    }
}
