//! TOML configuration files: unknown keys are refused, every error names the key.
//!
//! The keys every process's config shares are declared here once, each with its one rule:
//! `log_level` ([`LogLevel`]), `[bus]` ([`BusSection`]) and `[rt]`
//! ([`RtSettings`](crate::rt::RtSettings): lightseekd applies its own, the skeleton every other
//! process's, through [`CommonSection`]). They are fields of each process's config rather than
//! one `#[serde(flatten)]`ed struct: serde's flatten does not combine with
//! `deny_unknown_fields` and loses toml's line numbers.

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
    /// The file is not valid TOML for the process: a wrong type, an unknown key, or a value
    /// a validating type refused as it was read. `key` is its dotted path (`serial.baud`,
    /// `robots[1].id`; empty for a syntax error), toml's message shows its line.
    #[error("config file {path}: {}{error}", key_prefix(key))]
    Parse {
        /// The path (or origin) as given.
        path: String,
        /// The dotted key of the value that did not parse.
        key: String,
        /// toml's error, with the line (boxed: it is large, the `Ok` paths are not).
        error: Box<toml::de::Error>,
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
    /// A rule of the process's own over more than one value (a preset and a `[controller]`
    /// both given, a loop period two keys set), in its own words; `key` is the one to fix.
    #[error("{message}")]
    Rule {
        /// The dotted TOML key.
        key: String,
        /// The process's message, which names the key.
        message: String,
    },
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() || key == "." { String::new() } else { format!("`{key}`: ") }
}

impl ConfigError {
    /// A value that breaks a rule; `key` is the dotted TOML key.
    pub fn invalid(key: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> Self {
        ConfigError::Invalid { key: key.to_owned(), value: value.to_string(), rule: rule.into() }
    }

    /// A rule of the process's own; `message` names `key`.
    pub fn rule(key: &str, message: impl Into<String>) -> Self {
        ConfigError::Rule { key: key.to_owned(), message: message.into() }
    }

    /// The dotted key the error is about, if it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid { key, .. } | ConfigError::Rule { key, .. } => Some(key),
            ConfigError::Parse { key, .. } if !key.is_empty() && key != "." => Some(key),
            _ => None,
        }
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

/// Parses `text`; `origin` names it in errors, with the dotted key of a value that does not
/// deserialize.
pub fn parse_config<T: DeserializeOwned>(origin: &str, text: &str) -> Result<T, ConfigError> {
    let parse_error = |key: String, error| ConfigError::Parse { path: origin.to_owned(), key, error: Box::new(error) };
    let de = toml::Deserializer::parse(text).map_err(|e| parse_error(String::new(), e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        parse_error(key, e.into_inner())
    })
}

/// Checks `value > 0` and finite: [`Positive`]'s rule, for a value checked at validation.
pub fn positive(key: &str, value: f64) -> Result<f64, ConfigError> {
    Positive::try_from(value).map(Positive::get).map_err(|rule| ConfigError::invalid(key, value, rule))
}

/// A finite number > 0, checked as it is read (`#[serde(try_from = "f64")]`) or parsed (a
/// flag: `FromStr`); a file's bad value is named by its dotted path.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct Positive(f64);

/// A finite number >= 0 (0 often meaning off), checked as [`Positive`] is.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct NonNegative(f64);

macro_rules! checked_f64 {
    ($ty:ident, $ok:expr, $rule:literal) => {
        impl $ty {
            /// The rule's words.
            pub const RULE: &'static str = $rule;

            /// The number.
            pub fn get(self) -> f64 {
                self.0
            }
        }

        impl TryFrom<f64> for $ty {
            type Error = String;
            fn try_from(v: f64) -> Result<Self, String> {
                let ok: fn(f64) -> bool = $ok;
                if ok(v) { Ok($ty(v)) } else { Err(format!("{v}: {}", $ty::RULE)) }
            }
        }

        impl From<$ty> for f64 {
            fn from(v: $ty) -> f64 {
                v.0
            }
        }

        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                let v: f64 = s.trim().parse().map_err(|e| format!("{s:?}: {e}"))?;
                $ty::try_from(v)
            }
        }
    };
}

checked_f64!(Positive, |v| v.is_finite() && v > 0.0, "must be finite and > 0");
checked_f64!(NonNegative, |v| v.is_finite() && v >= 0.0, "must be finite and >= 0");

/// What the skeleton ([`crate::process`]) reads from every process's config, besides what the
/// process validates itself.
pub trait CommonSection {
    /// The `[rt]` section the skeleton checks ([`RtSettings::check`](crate::rt::RtSettings::check))
    /// and applies once logging is up, before `run` (each setting the OS refuses is a warning);
    /// `None` for a process that applies its own (lightseekd, after opening its ports) or has
    /// none (tb3-sim).
    fn skeleton_rt(&self) -> Option<crate::rt::RtSettings>;
}

/// The levels a `log_level` directive may name (any case).
pub const LOG_LEVELS: [&str; 6] = ["off", "error", "warn", "info", "debug", "trace"];

/// `log_level`, the same key in every process's config and the same `--log-level` flag: the
/// tracing filter to start with (`RUST_LOG` wins over both). One rule for every process: a
/// level (`info`) or comma-separated directives whose level comes last (`info,rustdds=error`,
/// `motor_bridge=trace`), each level one of [`LOG_LEVELS`] in any case, and the whole a filter
/// tracing accepts. A bare word that is not a level (`loud`, `infoo`) is refused: tracing would
/// take it for a target and log that target at trace. Kept lowercase.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct LogLevel(String);

impl LogLevel {
    /// Checks `value` (see the type's docs); the error names the `log_level` key.
    pub fn new(value: &str) -> Result<LogLevel, ConfigError> {
        let level = value.trim().to_ascii_lowercase();
        let rule = || {
            format!(
                "must be a level ({}) or a tracing filter whose directives end in one, such as \
                 info,rustdds=error or motor_bridge=trace",
                LOG_LEVELS.join(", ")
            )
        };
        let directives: Vec<&str> = level.split(',').map(str::trim).filter(|d| !d.is_empty()).collect();
        let each_has_a_level = directives.iter().all(|d| {
            let named = d.rsplit_once('=').map_or(*d, |(_, l)| l);
            LOG_LEVELS.contains(&named)
        });
        if directives.is_empty() || !each_has_a_level || tracing_subscriber::EnvFilter::try_new(&level).is_err() {
            return Err(ConfigError::invalid("log_level", format!("{value:?}"), rule()));
        }
        Ok(LogLevel(level))
    }

    /// The filter, lowercase.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl Default for LogLevel {
    fn default() -> Self {
        LogLevel("info".to_owned())
    }
}

impl std::fmt::Display for LogLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl TryFrom<String> for LogLevel {
    type Error = ConfigError;
    fn try_from(value: String) -> Result<Self, ConfigError> {
        LogLevel::new(&value)
    }
}

impl From<LogLevel> for String {
    fn from(level: LogLevel) -> String {
        level.0
    }
}

impl std::str::FromStr for LogLevel {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        LogLevel::new(s)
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

impl BusSection {
    /// The bus services under `prefix`: the one check of `bus.prefix` (the error names it).
    pub fn service_names(&self) -> Result<lightseek_bus::ServiceNames, ConfigError> {
        lightseek_bus::ServiceNames::new(&self.prefix)
            .map_err(|e| ConfigError::invalid("bus.prefix", format!("{:?}", self.prefix), e.to_string()))
    }
}

impl Default for BusSection {
    fn default() -> Self {
        BusSection { prefix: lightseek_bus::DEFAULT_PREFIX.to_owned() }
    }
}
