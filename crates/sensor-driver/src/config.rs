//! The TOML config (every key optional), CLI overrides, and validation into [`Settings`].
//! Every error names the dotted TOML key, whether the value came from the file or a flag (the
//! keys every process shares, `log_level` and `bus.prefix`, are refused as the file is read,
//! and their flags by clap, which names the flag).

use lightseek_bus::ServiceNames;
use lightseek_lux::{DEFAULT_MAX_VALUE, ParserConfig};
use lightseek_runtime::ConfigError;
use serde::Deserialize;

use crate::cli::Cli;
use lightseek_runtime::config::{BusSection, LogLevel};

/// The levels a `log_level` directive may name: every process's one rule
/// ([`LogLevel`](lightseek_runtime::config::LogLevel)).
pub use lightseek_runtime::config::LOG_LEVELS;

/// Longest accepted read timeout: the loop checks for shutdown between reads.
pub const MAX_READ_TIMEOUT_MS: u64 = 1_000;

/// Shortest accepted health period, so health records cannot flood the bus.
pub const MIN_HEALTH_PERIOD_MS: u64 = 10;

/// `[serial]`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SerialSection {
    /// Device path (a udev symlink in production).
    pub port: String,
    /// Line speed.
    pub baud: u32,
    /// How long one read waits for bytes; bounds how late a shutdown is noticed.
    pub read_timeout_ms: u64,
    /// First delay before reopening a lost port.
    pub reconnect_min_ms: u64,
    /// Longest delay between reopen attempts.
    pub reconnect_max_ms: u64,
}

impl Default for SerialSection {
    fn default() -> Self {
        Self {
            port: "/dev/lightsensor".to_owned(),
            baud: lightseek_lux::BAUD_RATE,
            read_timeout_ms: 20,
            reconnect_min_ms: 100,
            reconnect_max_ms: 500,
        }
    }
}

/// `[parser]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParserSection {
    /// Largest accepted sample value.
    pub max_value: f64,
}

impl Default for ParserSection {
    fn default() -> Self {
        Self { max_value: DEFAULT_MAX_VALUE }
    }
}

/// `[health]`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HealthSection {
    /// Period of the `Health` record.
    pub period_ms: u64,
}

impl Default for HealthSection {
    fn default() -> Self {
        Self { period_ms: 1_000 }
    }
}

/// The file as written; see [`Settings`] for the checked form.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FileConfig {
    /// Default log level, checked as it is read ([`LogLevel`]).
    pub log_level: LogLevel,
    /// `[serial]`.
    pub serial: SerialSection,
    /// `[bus]`.
    pub bus: BusSection,
    /// `[parser]`.
    pub parser: ParserSection,
    /// `[health]`.
    pub health: HealthSection,
    /// `[rt]`: SCHED_FIFO, mlockall, CPU pinning, applied by the skeleton before the process
    /// runs (default: none; the systemd unit sets the scheduler).
    pub rt: lightseek_runtime::rt::RtSettings,
}

impl lightseek_runtime::config::CommonSection for FileConfig {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        Some(self.rt)
    }
}

impl FileConfig {
    /// Flags win over the file.
    pub fn apply_cli(&mut self, cli: &Cli) {
        if let Some(port) = &cli.port {
            self.serial.port.clone_from(port);
        }
        if let Some(baud) = cli.baud {
            self.serial.baud = baud;
        }
        if let Some(prefix) = &cli.prefix {
            self.bus.prefix.clone_from(prefix);
        }
        if let Some(max_value) = cli.max_value {
            self.parser.max_value = max_value;
        }
        if let Some(level) = &cli.log_level {
            self.log_level.clone_from(level);
        }
    }
}

/// Everything the driver needs, checked. Only [`Settings::validate`] builds one, so the
/// loop never sees an unchecked value.
#[derive(Debug, Clone)]
pub struct Settings {
    port: String,
    baud: u32,
    read_timeout_ms: u64,
    reconnect_min_ms: u64,
    reconnect_max_ms: u64,
    names: ServiceNames,
    parser: ParserConfig,
    health_period_ms: u64,
    log_level: String,
    wait_for_port: bool,
}

impl Settings {
    /// Serial device path.
    pub fn port(&self) -> &str {
        &self.port
    }

    /// Line speed.
    pub fn baud(&self) -> u32 {
        self.baud
    }

    /// How long one read waits, which bounds how late a stop request is seen.
    pub fn read_timeout_ms(&self) -> u64 {
        self.read_timeout_ms
    }

    /// First reconnect delay.
    pub fn reconnect_min_ms(&self) -> u64 {
        self.reconnect_min_ms
    }

    /// Longest reconnect delay.
    pub fn reconnect_max_ms(&self) -> u64 {
        self.reconnect_max_ms
    }

    /// Bus service names.
    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// Parser limits.
    pub fn parser(&self) -> ParserConfig {
        self.parser
    }

    /// Health record period.
    pub fn health_period_ms(&self) -> u64 {
        self.health_period_ms
    }

    /// Default log level (lower case); `RUST_LOG` overrides it.
    pub fn log_level(&self) -> &str {
        &self.log_level
    }

    /// Keep retrying a missing port at startup instead of exiting with code 3.
    pub fn wait_for_port(&self) -> bool {
        self.wait_for_port
    }
}

impl Settings {
    /// Checks every value; the error names the first bad key.
    pub fn validate(config: &FileConfig, wait_for_port: bool) -> Result<Self, ConfigError> {
        let serial = &config.serial;
        if serial.port.trim().is_empty() {
            return Err(ConfigError::invalid("serial.port", format!("{:?}", serial.port), "must not be empty"));
        }
        if serial.baud == 0 {
            return Err(ConfigError::invalid("serial.baud", serial.baud, "must be > 0"));
        }
        if !(1..=MAX_READ_TIMEOUT_MS).contains(&serial.read_timeout_ms) {
            return Err(ConfigError::invalid(
                "serial.read_timeout_ms",
                serial.read_timeout_ms,
                format!("must be in 1..={MAX_READ_TIMEOUT_MS}"),
            ));
        }
        if serial.reconnect_min_ms == 0 {
            return Err(ConfigError::invalid("serial.reconnect_min_ms", serial.reconnect_min_ms, "must be > 0"));
        }
        if serial.reconnect_min_ms > serial.reconnect_max_ms {
            return Err(ConfigError::invalid(
                "serial.reconnect_min_ms",
                serial.reconnect_min_ms,
                format!("must be <= serial.reconnect_max_ms ({})", serial.reconnect_max_ms),
            ));
        }
        let names = lightseek_runtime::config::service_names(&config.bus.prefix)?;
        let parser = ParserConfig::new(config.parser.max_value).map_err(|_| {
            ConfigError::invalid("parser.max_value", config.parser.max_value, "must be finite and >= 0")
        })?;
        if config.health.period_ms < MIN_HEALTH_PERIOD_MS {
            return Err(ConfigError::invalid(
                "health.period_ms",
                config.health.period_ms,
                format!("must be >= {MIN_HEALTH_PERIOD_MS}"),
            ));
        }
        Ok(Self {
            port: serial.port.clone(),
            baud: serial.baud,
            read_timeout_ms: serial.read_timeout_ms,
            reconnect_min_ms: serial.reconnect_min_ms,
            reconnect_max_ms: serial.reconnect_max_ms,
            names,
            parser,
            health_period_ms: config.health.period_ms,
            log_level: config.log_level.to_string(),
            wait_for_port,
        })
    }
}
