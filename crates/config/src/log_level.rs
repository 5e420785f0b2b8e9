//! `log_level`: the same key in every process's config and the same `--log-level` flag.

use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// The levels a `log_level` directive may name (any case).
pub const LOG_LEVELS: [&str; 6] = ["off", "error", "warn", "info", "debug", "trace"];

/// The tracing filter a process starts with (`RUST_LOG` wins over it). One rule for every
/// process, checked here without tracing so the pure crates need not link it: lowercased, one
/// or more comma-separated directives (each trimmed, empty ones dropped), each either a
/// level or `target=level`, the level one of [`LOG_LEVELS`], the target `[a-z0-9_:.-]+` (any
/// case as written). So `info`, `info,rustdds=error`, `motor_bridge=trace`. A bare word that is
/// not a level (`loud`, `infoo`, `info,lightseekd`) is refused: tracing would take it for a
/// target and log that target at trace. Every value accepted is one tracing's `EnvFilter`
/// accepts (lightseek-runtime's tests check it). Kept lowercase, the directives rejoined
/// without the spaces tracing refuses.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct LogLevel(String);

fn is_target(target: &str) -> bool {
    !target.is_empty()
        && target.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || matches!(c, '_' | ':' | '.' | '-'))
}

fn is_directive(directive: &str) -> bool {
    match directive.split_once('=') {
        Some((target, level)) => is_target(target) && LOG_LEVELS.contains(&level),
        None => LOG_LEVELS.contains(&directive),
    }
}

/// A `log_level` value [`LogLevel`] refused: the value and the rule, not the key, so the
/// parser names the file's dotted key before it and clap the flag (`--log-level`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("log filter {value:?} {}", LogLevel::rule())]
pub struct LogLevelError {
    /// The value as given.
    pub value: String,
}

impl LogLevel {
    /// Checks `value` (see the type's docs); the error names the `log_level` key.
    pub fn new(value: &str) -> Result<LogLevel, ConfigError> {
        LogLevel::parse(value)
            .map_err(|e| ConfigError::invalid("log_level", format!("{:?}", e.value), LogLevel::rule()))
    }

    /// The rule's words.
    pub fn rule() -> String {
        format!(
            "must be a level ({}) or a tracing filter whose directives end in one, such as \
             info,rustdds=error or motor_bridge=trace",
            LOG_LEVELS.join(", ")
        )
    }

    fn parse(value: &str) -> Result<LogLevel, LogLevelError> {
        let lower = value.to_ascii_lowercase();
        let directives: Vec<&str> = lower.split(',').map(str::trim).filter(|d| !d.is_empty()).collect();
        if directives.is_empty() || !directives.iter().all(|d| is_directive(d)) {
            return Err(LogLevelError { value: value.to_owned() });
        }
        Ok(LogLevel(directives.join(",")))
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
    type Error = LogLevelError;
    fn try_from(value: String) -> Result<Self, LogLevelError> {
        LogLevel::parse(&value)
    }
}

impl From<LogLevel> for String {
    fn from(level: LogLevel) -> String {
        level.0
    }
}

/// A `--log-level` flag: clap shows the error after the flag's name.
impl std::str::FromStr for LogLevel {
    type Err = LogLevelError;
    fn from_str(s: &str) -> Result<Self, LogLevelError> {
        LogLevel::parse(s)
    }
}
