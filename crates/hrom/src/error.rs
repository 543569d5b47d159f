//! Errors of the model crate: small `Copy` values, no allocation.
use core::fmt;

/// What went wrong in a model call. Every variant names the offending field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HromError {
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// Name of the field or argument.
        field: &'static str,
    },
    /// A value lies outside its allowed range `[min, max]`.
    OutOfRange {
        /// Name of the field or argument.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// An inverse-kinematics target the leg cannot reach within its joint box.
    OutOfReach {
        /// Which joint coordinate would leave its box: `"r"`, `"phi"` or `"gamma"`.
        joint: &'static str,
        /// The value that coordinate would need.
        value: f64,
    },
    /// A kinematic map is singular at this posture (e.g. a straight knee).
    Singular {
        /// What is singular.
        what: &'static str,
    },
}

impl fmt::Display for HromError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            HromError::NonFinite { field } => write!(f, "{field} is not finite"),
            HromError::OutOfRange { field, value, min, max } => {
                write!(f, "{field} = {value} is outside [{min}, {max}]")
            }
            HromError::OutOfReach { joint, value } => {
                write!(f, "target out of reach: leg coordinate {joint} would be {value}")
            }
            HromError::Singular { what } => write!(f, "{what}"),
        }
    }
}

impl core::error::Error for HromError {}

/// `Ok` if `v` is finite, else [`HromError::NonFinite`] naming `field`.
pub fn check_finite(field: &'static str, v: f64) -> Result<(), HromError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(HromError::NonFinite { field })
    }
}

/// `Ok` if `v` is finite and in `[min, max]`.
pub fn check_range(field: &'static str, v: f64, min: f64, max: f64) -> Result<(), HromError> {
    check_finite(field, v)?;
    if v < min || v > max {
        Err(HromError::OutOfRange { field, value: v, min, max })
    } else {
        Ok(())
    }
}

/// `Ok` if every entry of `values` is finite.
pub fn check_all_finite(field: &'static str, values: &[f64]) -> Result<(), HromError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(HromError::NonFinite { field })
    }
}
