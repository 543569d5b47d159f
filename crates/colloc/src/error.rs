//! Errors of the collocation layer: bad input or bad setup. A failed QP is not an error but an
//! [`crate::ScpStatus`].

/// What went wrong while setting up or feeding a problem. Every variant names the offending field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollocError {
    /// A numeric setting is outside its allowed range.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    OutOfRange {
        /// Name of the field, e.g. `horizon.knots`.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Human-readable allowed range.
        allowed: &'static str,
    },
    /// A size above its bound in [`crate::bounds`] (memory and time of a solve).
    #[error("invalid value for `{field}`: {value} is above {max} ({why})")]
    TooLarge {
        /// Name of the field, e.g. `knots`.
        field: &'static str,
        /// The rejected value.
        value: u64,
        /// The largest value accepted.
        max: u64,
        /// What the bound protects, measured.
        why: &'static str,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("non-finite value in `{field}` at index {index}")]
    NonFinite {
        /// Name of the field, e.g. `x0`.
        field: &'static str,
        /// Index of the first non-finite entry.
        index: usize,
    },
    /// The gait schedule does not fit the knot grid or is otherwise inconsistent.
    #[error("inconsistent gait in `{field}`: {reason}")]
    InconsistentGait {
        /// Name of the field, e.g. `gait.phase_offset[2]`.
        field: &'static str,
        /// Why it is inconsistent.
        reason: &'static str,
    },
    /// The model rejected its parameters or slope.
    #[error("model error: {0:?}")]
    Model(hrom::HromError),
    /// Clarabel refused the problem set-up (should not happen for a validated problem).
    #[error("QP set-up failed: {0}")]
    QpSetup(&'static str),
}

impl From<hrom::HromError> for CollocError {
    fn from(e: hrom::HromError) -> Self {
        CollocError::Model(e)
    }
}

pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
) -> Result<(), CollocError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(CollocError::OutOfRange { field, value, allowed })
    }
}

pub(crate) fn check_max(
    field: &'static str,
    value: u64,
    max: u64,
    why: &'static str,
) -> Result<(), CollocError> {
    if value <= max {
        Ok(())
    } else {
        Err(CollocError::TooLarge { field, value, max, why })
    }
}

pub(crate) fn check_finite(field: &'static str, v: &[f64]) -> Result<(), CollocError> {
    match v.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(CollocError::NonFinite { field, index }),
        None => Ok(()),
    }
}
