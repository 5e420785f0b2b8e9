//! The bridge's configuration: a TOML file (every key optional), CLI overrides on top, then
//! one validation pass that names the offending key.

use std::path::PathBuf;

use lightseek_bus::ServiceNames;
use lightseek_runtime::ConfigError;
use lightseek_runtime::config::{BusPrefix, BusSection, LogLevel};
use lightseek_tb3::{DriveLimits, MotorKind};
use serde::Deserialize;

/// `[serial]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SerialConfig {
    /// Device path (a udev symlink on the robot).
    pub port: PathBuf,
    /// Baud rate (ignored by the OpenCR's USB CDC, but set anyway).
    pub baud: u32,
}

impl Default for SerialConfig {
    fn default() -> Self {
        Self { port: PathBuf::from("/dev/opencr"), baud: 1_000_000 }
    }
}

/// `[limits]`: what the bridge will ever send, whatever it is asked.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitsConfig {
    /// Base forward speed limit.
    pub max_linear_mps: f64,
    /// Base yaw rate limit.
    pub max_angular_radps: f64,
    /// Per-wheel speed limit.
    pub max_wheel_radps: f64,
}

impl Default for LimitsConfig {
    fn default() -> Self {
        let l = DriveLimits::TB3_BURGER;
        Self {
            max_linear_mps: l.max_linear_mps,
            max_angular_radps: l.max_angular_radps,
            max_wheel_radps: l.max_wheel_radps,
        }
    }
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// `[serial]`.
    pub serial: SerialConfig,
    /// Which device sits on the serial port: `opencr` (the OpenCR board, id 200, twist
    /// commands) or `xl430` (two XL430-W250 servos, ids 1 left and 2 right, wheel speeds).
    pub mode: MotorKind,
    /// Longest time between device cycles when no command arrives (a new command starts a
    /// cycle at once).
    pub period_ms: u64,
    /// A command older than this is replaced by zero (the bridge's safety watchdog).
    pub cmd_timeout_ms: u64,
    /// How long to wait for each status packet.
    pub reply_timeout_ms: u64,
    /// Consecutive failed cycles after which the port is closed and reopened.
    pub reconnect_after_failed_cycles: u32,
    /// Be awake just before the daemon's next command is due and poll for it (at most
    /// 0.4 ms per command, ~2 % of a core at 100 Hz), so it reaches the wheels without a
    /// cross-process wake-up; `false` waits for the command's event instead.
    pub poll_before_command: bool,
    /// `[bus]`.
    pub bus: BusSection,
    /// `[limits]`.
    pub limits: LimitsConfig,
    /// tracing filter (`info`, `debug`, `motor_bridge=trace`, ...), checked as it is read
    /// ([`LogLevel`]); `RUST_LOG` wins.
    pub log_level: LogLevel,
    /// `[rt]`: SCHED_FIFO, mlockall, CPU pinning, applied by the skeleton before the process
    /// runs (default: none; the systemd unit sets the scheduler).
    pub rt: lightseek_runtime::rt::RtSettings,
}

impl lightseek_runtime::config::CommonSection for Config {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        Some(self.rt)
    }
}

impl Default for Config {
    fn default() -> Self {
        Self {
            serial: SerialConfig::default(),
            mode: MotorKind::default(),
            period_ms: 20,
            cmd_timeout_ms: 200,
            reply_timeout_ms: 20,
            reconnect_after_failed_cycles: 25,
            poll_before_command: true,
            bus: BusSection::default(),
            limits: LimitsConfig::default(),
            log_level: LogLevel::default(),
            rt: lightseek_runtime::rt::RtSettings::default(),
        }
    }
}

/// Command-line values that replace file values when given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// `--port`: `serial.port`.
    pub port: Option<PathBuf>,
    /// `--mode`: `mode`.
    pub mode: Option<MotorKind>,
    /// `--prefix`: `bus.prefix`.
    pub prefix: Option<BusPrefix>,
    /// `--cmd-timeout-ms`: `cmd_timeout_ms`.
    pub cmd_timeout_ms: Option<u64>,
    /// `--log-level`: `log_level`.
    pub log_level: Option<LogLevel>,
}

/// A checked configuration, in the units the loop uses.
#[derive(Debug, Clone)]
pub struct Settings {
    /// `serial.port`.
    pub port: PathBuf,
    /// `serial.baud`.
    pub baud: u32,
    /// `mode`: the motor path.
    pub mode: MotorKind,
    /// `period_ms`.
    pub period_ns: u64,
    /// `cmd_timeout_ms`.
    pub cmd_timeout_ns: u64,
    /// `reply_timeout_ms`.
    pub reply_timeout_ns: u64,
    /// `reconnect_after_failed_cycles`.
    pub reconnect_after_failed_cycles: u32,
    /// `poll_before_command`.
    pub spin: bool,
    /// The bus services under `bus.prefix`.
    pub names: ServiceNames,
    /// `[limits]`, within the Burger's.
    pub limits: DriveLimits,
    /// `log_level`.
    pub log_level: String,
}

const NS_PER_MS: u64 = 1_000_000;

impl Config {
    /// Applies the command line on top of the file.
    pub fn apply(&mut self, o: Overrides) {
        if let Some(port) = o.port {
            self.serial.port = port;
        }
        if let Some(mode) = o.mode {
            self.mode = mode;
        }
        if let Some(prefix) = o.prefix {
            self.bus.prefix = prefix;
        }
        if let Some(ms) = o.cmd_timeout_ms {
            self.cmd_timeout_ms = ms;
        }
        if let Some(level) = o.log_level {
            self.log_level = level;
        }
    }

    /// Checks every value; the error names the first bad key.
    pub fn validate(&self) -> Result<Settings, ConfigError> {
        if self.serial.port.as_os_str().is_empty() {
            return Err(ConfigError::invalid("serial.port", "\"\"", "must name a device"));
        }
        if self.serial.baud == 0 {
            return Err(ConfigError::invalid("serial.baud", 0, "must be > 0"));
        }
        let period_ms = in_range("period_ms", self.period_ms, 1, 1000)?;
        let cmd_timeout_ms = in_range("cmd_timeout_ms", self.cmd_timeout_ms, 1, 10_000)?;
        let reply_timeout_ms = in_range("reply_timeout_ms", self.reply_timeout_ms, 1, 1000)?;
        if self.reconnect_after_failed_cycles == 0 {
            return Err(ConfigError::invalid("reconnect_after_failed_cycles", 0, "must be >= 1"));
        }
        let names = lightseek_runtime::config::service_names(&self.bus.prefix)?;
        // A config may tighten the robot's limits, never widen them: the one rule.
        let limits = DriveLimits {
            max_linear_mps: self.limits.max_linear_mps,
            max_angular_radps: self.limits.max_angular_radps,
            max_wheel_radps: self.limits.max_wheel_radps,
        };
        limits
            .check_tightens(&DriveLimits::TB3_BURGER)
            .map_err(|e| ConfigError::invalid(&format!("limits.{}", e.field), e.value, e.to_string()))?;
        Ok(Settings {
            port: self.serial.port.clone(),
            baud: self.serial.baud,
            mode: self.mode,
            period_ns: period_ms * NS_PER_MS,
            cmd_timeout_ns: cmd_timeout_ms * NS_PER_MS,
            reply_timeout_ns: reply_timeout_ms * NS_PER_MS,
            reconnect_after_failed_cycles: self.reconnect_after_failed_cycles,
            spin: self.poll_before_command,
            names,
            limits,
            log_level: self.log_level.to_string(),
        })
    }
}

fn in_range(key: &str, value: u64, min: u64, max: u64) -> Result<u64, ConfigError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(ConfigError::invalid(key, value, format!("must be in {min}..={max}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_runtime::config::parse_config;

    fn parse(text: &str) -> Result<Config, ConfigError> {
        parse_config("test.toml", text)
    }

    #[test]
    fn defaults_are_the_documented_values() {
        let s = match Config::default().validate() {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(s.port, PathBuf::from("/dev/opencr"));
        assert_eq!(s.baud, 1_000_000);
        assert_eq!(s.mode, MotorKind::Opencr);
        assert_eq!(s.period_ns, 20_000_000);
        assert_eq!(s.cmd_timeout_ns, 200_000_000);
        assert_eq!(s.reply_timeout_ns, 20_000_000);
        assert_eq!(s.reconnect_after_failed_cycles, 25);
        assert_eq!(s.names.prefix(), "lightseek");
        assert_eq!(s.limits, DriveLimits::TB3_BURGER);
    }

    #[test]
    fn a_full_file_parses_and_the_command_line_wins() {
        let text = r#"
            mode = "xl430"
            period_ms = 10
            cmd_timeout_ms = 300
            reply_timeout_ms = 5
            log_level = "debug"
            [serial]
            port = "/dev/ttyUSB0"
            baud = 57600
            [bus]
            prefix = "robot"
            [limits]
            max_linear_mps = 0.1
        "#;
        let mut c = match parse(text) {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(c.mode, MotorKind::Xl430);
        assert_eq!(c.limits.max_linear_mps, 0.1);
        assert_eq!(c.limits.max_angular_radps, 2.84);
        c.apply(Overrides {
            port: Some(PathBuf::from("/tmp/pty")),
            mode: Some(MotorKind::Opencr),
            prefix: Some(BusPrefix::new("other").unwrap()),
            cmd_timeout_ms: Some(150),
            log_level: None,
        });
        let s = match c.validate() {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(s.port, PathBuf::from("/tmp/pty"));
        assert_eq!(s.baud, 57600);
        assert_eq!(s.mode, MotorKind::Opencr);
        assert_eq!(s.period_ns, 10_000_000);
        assert_eq!(s.cmd_timeout_ns, 150_000_000);
        assert_eq!(s.reply_timeout_ns, 5_000_000);
        assert_eq!(s.names.prefix(), "other");
        assert_eq!(s.log_level, "debug");
    }

    #[test]
    fn unknown_keys_and_bad_modes_are_named() {
        let e = match parse("perod_ms = 5") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("typo accepted"),
        };
        assert!(e.contains("perod_ms"), "{e}");
        let e = match parse("[serial]\nspeed = 5") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("typo accepted"),
        };
        assert!(e.contains("speed"), "{e}");
        let e = match parse("mode = \"can\"") {
            Err(e) => e.to_string(),
            Ok(_) => panic!("bad mode accepted"),
        };
        assert!(e.contains("mode") && e.contains("can"), "{e}");
    }

    #[test]
    fn invalid_values_name_their_key() {
        let cases: [(&str, &str); 7] = [
            ("period_ms = 0", "period_ms"),
            ("cmd_timeout_ms = 0", "cmd_timeout_ms"),
            ("reply_timeout_ms = 5000", "reply_timeout_ms"),
            ("reconnect_after_failed_cycles = 0", "reconnect_after_failed_cycles"),
            ("[serial]\nbaud = 0", "serial.baud"),
            ("[serial]\nport = \"\"", "serial.port"),
            ("[limits]\nmax_wheel_radps = -1.0", "limits.max_wheel_radps"),
        ];
        for (text, key) in cases {
            let c = match parse(text) {
                Ok(c) => c,
                Err(e) => panic!("{text}: {e}"),
            };
            match c.validate() {
                Ok(_) => panic!("{text} accepted"),
                Err(e) => assert!(e.to_string().contains(&format!("`{key}`")), "{text}: {e}"),
            }
        }
        let c = match parse("[limits]\nmax_linear_mps = nan") {
            Ok(c) => c,
            Err(e) => panic!("{e}"),
        };
        assert!(c.validate().is_err());
    }

    #[test]
    fn the_shared_keys_are_refused_as_read() {
        for (text, key) in [("[bus]\nprefix = \"a//b\"", "bus.prefix"), ("log_level = \"[[[\"", "log_level")] {
            match parse(text) {
                Ok(_) => panic!("{text} accepted"),
                Err(e) => assert_eq!(e.key(), Some(key), "{text}: {e}"),
            }
        }
    }
}
