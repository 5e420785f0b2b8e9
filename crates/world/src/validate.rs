//! Configuration errors shared by every model's `validate()`.
//!
//! Each error names the offending key (dotted path as it appears in a TOML preset) and the
//! rule it broke, so a user editing a preset knows exactly what to fix.

use thiserror::Error;

/// A configuration value broke a rule.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// NaN or infinite.
    #[error("`{field}` must be finite, got {value}")]
    NonFinite {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// Below zero where zero or more is required.
    #[error("`{field}` must not be negative, got {value}")]
    Negative {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// Zero or below where strictly positive is required.
    #[error("`{field}` must be positive, got {value}")]
    NotPositive {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
    },
    /// Outside an allowed interval.
    #[error("`{field}` must be in {range}, got {value}")]
    OutOfRange {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
        /// The allowed interval.
        range: &'static str,
    },
    /// Smaller than another value it depends on.
    #[error("`{field}` must be at least {min} ({reason}), got {value}")]
    BelowMinimum {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
        /// The minimum.
        min: f64,
        /// What the minimum comes from.
        reason: &'static str,
    },
    /// Larger than a limit it depends on.
    #[error("`{field}` must be at most {max} ({reason}), got {value}")]
    AboveMaximum {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
        /// The maximum.
        max: f64,
        /// What the maximum comes from.
        reason: &'static str,
    },
    /// A list that needs at least one entry is empty.
    #[error("`{field}` must have at least one entry")]
    Empty {
        /// The dotted key.
        field: String,
    },
    /// Waypoint times must increase strictly so every segment has a duration.
    #[error("`{field}` must be later than the previous entry's, got {value}")]
    NotIncreasing {
        /// The dotted key.
        field: String,
        /// The offending value.
        value: f64,
    },
}

impl ConfigError {
    /// The dotted key that broke the rule.
    pub fn field(&self) -> &str {
        match self {
            ConfigError::NonFinite { field, .. }
            | ConfigError::Negative { field, .. }
            | ConfigError::NotPositive { field, .. }
            | ConfigError::OutOfRange { field, .. }
            | ConfigError::BelowMinimum { field, .. }
            | ConfigError::AboveMaximum { field, .. }
            | ConfigError::Empty { field }
            | ConfigError::NotIncreasing { field, .. } => field,
        }
    }

    /// Prefixes the key with the table it sits in (`kx` inside `field` becomes `field.kx`),
    /// so a nested config reports the full path.
    #[must_use]
    pub fn within(mut self, prefix: &str) -> Self {
        let field = match &mut self {
            ConfigError::NonFinite { field, .. }
            | ConfigError::Negative { field, .. }
            | ConfigError::NotPositive { field, .. }
            | ConfigError::OutOfRange { field, .. }
            | ConfigError::BelowMinimum { field, .. }
            | ConfigError::AboveMaximum { field, .. }
            | ConfigError::Empty { field }
            | ConfigError::NotIncreasing { field, .. } => field,
        };
        *field = format!("{prefix}.{field}");
        self
    }
}

pub(crate) fn finite(field: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() { Ok(value) } else { Err(ConfigError::NonFinite { field: field.to_owned(), value }) }
}

pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, ConfigError> {
    finite(field, value)?;
    if value < 0.0 { Err(ConfigError::Negative { field: field.to_owned(), value }) } else { Ok(value) }
}

pub(crate) fn positive(field: &str, value: f64) -> Result<f64, ConfigError> {
    finite(field, value)?;
    if value > 0.0 { Ok(value) } else { Err(ConfigError::NotPositive { field: field.to_owned(), value }) }
}
