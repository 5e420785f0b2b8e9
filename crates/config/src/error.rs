//! The one config error: every variant names the dotted TOML key the user has to fix.

/// A value that parsed but breaks a rule: the dotted key, the value as written, the rule.
/// `Clone` and `PartialEq` (unlike [`ConfigError`], which carries I/O and toml errors), so the
/// pure crates' `validate()` return it and tests compare it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid config: `{key}` = {value}: {rule}")]
pub struct InvalidValue {
    /// The dotted TOML key (`controller.esc.c`, `robots[1].y_m`).
    pub key: String,
    /// The value as the user wrote it (rendered).
    pub value: String,
    /// What it must be.
    pub rule: String,
}

impl InvalidValue {
    /// `value` at `key` breaks `rule`.
    pub fn new(key: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> Self {
        InvalidValue { key: key.to_owned(), value: value.to_string(), rule: rule.into() }
    }

    /// The dotted key.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Prefixes the key with the table it sits in (`kx` inside `field` becomes `field.kx`), so
    /// a nested section's check reports the key from the file's root.
    #[must_use]
    pub fn within(mut self, table: &str) -> Self {
        self.key = format!("{table}.{}", self.key);
        self
    }
}

/// Why a configuration could not be loaded or validated; a process ends with its config exit
/// code on each one, since restarting will not fix it.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file named on the command line cannot be read (the process's loader reads it).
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
        /// The parser's error, with the line (toml's, boxed: it is large and the `Ok` paths
        /// are not; behind `dyn` so the error type does not need the parser: the crates that
        /// only validate build without it).
        error: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A value parsed but breaks a rule.
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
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
        ConfigError::Invalid(InvalidValue::new(key, value, rule))
    }

    /// A rule of the process's own; `message` names `key`.
    pub fn rule(key: &str, message: impl Into<String>) -> Self {
        ConfigError::Rule { key: key.to_owned(), message: message.into() }
    }

    /// The dotted key the error is about, if it is about one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid(InvalidValue { key, .. }) | ConfigError::Rule { key, .. } => Some(key),
            ConfigError::Parse { key, .. } if !key.is_empty() && key != "." => Some(key),
            _ => None,
        }
    }
}
