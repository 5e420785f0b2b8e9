//! TOML configuration files: unknown keys are refused, every error names the key.
//!
//! The config layer itself is pure and lives in `lightseek-config` (re-exported here, so
//! `lightseek_runtime::config::{ConfigError, LogLevel, BusSection, ...}` keep working): the one
//! [`ConfigError`], [`parse_config`], the validated values and the sections every process
//! shares (`log_level`, `[bus]`, `[rt]`). What needs the OS or the bus is here: reading the
//! file ([`load_config`]), the bus's names under a `bus.prefix` ([`service_names`]) and what
//! the skeleton reads from every config ([`CommonSection`]).

use std::path::Path;

pub use lightseek_config::{
    BusPrefix, BusSection, ConfigError, InvalidValue, LOG_LEVELS, LogLevel, LogLevelError, NonNegative, Positive,
    PrefixError, parse_config, positive,
};
use serde::de::DeserializeOwned;

/// Loads `T` from `path`, or `T::default()` when no file is given. `T` should use
/// `#[serde(default, deny_unknown_fields)]` so a typo is an error naming the key.
pub fn load_config<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T, ConfigError> {
    let Some(path) = path else { return Ok(T::default()) };
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigError::Read { path: path.display().to_string(), source })?;
    parse_config(&path.display().to_string(), &text)
}

/// The bus services under `bus.prefix` (a [`BusPrefix`]: its rule was checked as it was read);
/// iceoryx2 refusing a name the rule accepted is reported against `bus.prefix` too.
pub fn service_names(prefix: &BusPrefix) -> Result<lightseek_bus::ServiceNames, ConfigError> {
    lightseek_bus::ServiceNames::from_prefix(prefix)
        .map_err(|e| ConfigError::invalid("bus.prefix", format!("{:?}", prefix.as_str()), e.to_string()))
}

/// What the skeleton ([`crate::process`]) reads from every process's config, besides what the
/// process validates itself.
pub trait CommonSection {
    /// The `[rt]` section the skeleton checks ([`RtSettings::check`](crate::rt::RtSettings::check))
    /// and applies once logging is up, before `run` (each setting the OS refuses is a warning);
    /// `None` for a process that applies its own (lightseekd, after opening its ports) or has
    /// none (tb3-sim).
    fn skeleton_rt(&self) -> Option<crate::rt::RtSettings>;
}
