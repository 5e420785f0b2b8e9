//! TOML configuration files: unknown keys are refused, every error names the key.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Why a configuration could not be loaded or validated; each one ends the process with
/// [`Exit::Config`](crate::Exit::Config), since restarting will not fix it.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file named on the command line cannot be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not valid TOML for the process, or has an unknown key; toml's message
    /// names the key and its line.
    #[error("config file {path}: {source}")]
    Parse {
        /// The path (or origin) as given.
        path: String,
        /// toml's error, which names the key.
        source: toml::de::Error,
    },
    /// A value parsed but breaks a rule.
    #[error("invalid config: `{key}` = {value}: {rule}")]
    Invalid {
        /// The dotted TOML key.
        key: String,
        /// The value as the user wrote it (rendered).
        value: String,
        /// What it must be.
        rule: String,
    },
    /// A process's own validation error, shown as it is (it must name its key itself), for
    /// validations that predate this type or live in another crate.
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
}

impl ConfigError {
    /// A value that breaks a rule; `key` is the dotted TOML key.
    pub fn invalid(key: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> Self {
        ConfigError::Invalid { key: key.to_owned(), value: value.to_string(), rule: rule.into() }
    }

    /// Wraps a process's own validation error; its message is kept verbatim.
    pub fn other(error: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Self {
        ConfigError::Other(error.into())
    }
}

/// Loads `T` from `path`, or `T::default()` when no file is given. `T` should use
/// `#[serde(default, deny_unknown_fields)]` so a typo is an error naming the key.
pub fn load_config<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T, ConfigError> {
    let Some(path) = path else { return Ok(T::default()) };
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigError::Read { path: path.display().to_string(), source })?;
    parse_config(&path.display().to_string(), &text)
}

/// Parses `text`; `origin` names it in errors.
pub fn parse_config<T: DeserializeOwned>(origin: &str, text: &str) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|source| ConfigError::Parse { path: origin.to_owned(), source })
}

/// Checks `value > 0` and finite.
pub fn positive(key: &str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::invalid(key, value, "must be finite and > 0"))
    }
}

/// `[bus]`, the same section in every process's config: the stack's iceoryx2 service-name
/// prefix (processes talk only within one prefix; docs/bus.md).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BusSection {
    /// Service-name prefix.
    pub prefix: String,
}

impl Default for BusSection {
    fn default() -> Self {
        BusSection { prefix: lightseek_bus::DEFAULT_PREFIX.to_owned() }
    }
}
