//! The rules every model's `validate()` shares, as the one config error's [`InvalidValue`].
//!
//! Each error names the offending key and the rule it broke, so a user editing a preset knows
//! exactly what to fix. A model names its keys relative to its own table; the table around it
//! prefixes them ([`InvalidValue::within`]): the world's keys are relative to `[world]`, which
//! its caller adds (the simulator's preset: `world.sensor.period_s`).

pub use lightseek_config::InvalidValue;

pub(crate) fn finite(field: &str, value: f64) -> Result<f64, InvalidValue> {
    if value.is_finite() { Ok(value) } else { Err(InvalidValue::new(field, value, "must be finite")) }
}

pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, InvalidValue> {
    finite(field, value)?;
    if value < 0.0 { Err(InvalidValue::new(field, value, "must not be negative")) } else { Ok(value) }
}

pub(crate) fn positive(field: &str, value: f64) -> Result<f64, InvalidValue> {
    finite(field, value)?;
    if value > 0.0 { Ok(value) } else { Err(InvalidValue::new(field, value, "must be positive")) }
}

/// Outside `range` (written as the user reads it: `[0, 1)`).
pub(crate) fn out_of_range(field: &str, value: f64, range: &str) -> InvalidValue {
    InvalidValue::new(field, value, format!("must be in {range}"))
}
