//! Errors of the onboard crate: small `Copy` values naming the field, no allocation.
use core::fmt;
use hrom::HromError;

/// What went wrong in an onboard call. A rejected sensor frame is reported with this and the
/// previous command is held ([`crate::Onboard::step`]); configuration errors come from the
/// `validate` methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OnboardError {
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// Name of the field, e.g. `"imu.gyro"`.
        field: &'static str,
    },
    /// A value lies outside its allowed range `[min, max]`.
    OutOfRange {
        /// Name of the field.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// Sensor time did not advance by about one step (s): backwards, repeated or a jump.
    Time {
        /// Time of the rejected frame (s).
        t: f64,
        /// Time of the last accepted frame (s).
        previous: f64,
    },
    /// A plan with more knots than the buffer holds, fewer than two, or unsorted times.
    Plan {
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A leg reference or measurement the knee leg cannot map (e.g. a length beyond its reach).
    Leg {
        /// Leg index (0 FR, 1 FL, 2 HR, 3 HL).
        leg: usize,
        /// What the model said.
        error: HromError,
    },
    /// The model rejected a value.
    Model(HromError),
}

impl fmt::Display for OnboardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            OnboardError::NonFinite { field } => write!(f, "{field} is not finite"),
            OnboardError::OutOfRange { field, value, min, max } => {
                write!(f, "{field} = {value} is outside [{min}, {max}]")
            }
            OnboardError::Time { t, previous } => {
                write!(f, "sensor time {t} s does not follow the previous frame's {previous} s by one step")
            }
            OnboardError::Plan { reason } => write!(f, "plan rejected: {reason}"),
            OnboardError::Leg { leg, error } => write!(f, "leg {leg}: {error}"),
            OnboardError::Model(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for OnboardError {}

impl From<HromError> for OnboardError {
    fn from(e: HromError) -> Self {
        OnboardError::Model(e)
    }
}

/// `Ok` if every entry of `v` is finite.
pub(crate) fn check_finite(field: &'static str, v: &[f64]) -> Result<(), OnboardError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(OnboardError::NonFinite { field })
    }
}

/// `Ok` if `v` is finite and in `[min, max]`.
pub(crate) fn check_range(field: &'static str, v: f64, min: f64, max: f64) -> Result<(), OnboardError> {
    if !v.is_finite() {
        return Err(OnboardError::NonFinite { field });
    }
    if v < min || v > max {
        return Err(OnboardError::OutOfRange { field, value: v, min, max });
    }
    Ok(())
}
