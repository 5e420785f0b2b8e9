//! motor-bridge as a [`lightseek_runtime::Process`]: its command line, and the skeleton
//! around [`crate::bridge::run`] (load, flags, validation, logging, signals, exit code).

use std::path::{Path, PathBuf};

use crate::config::{Config, Overrides, Settings};
use clap::Parser;
use lightseek_runtime::config::{BusPrefix, LogLevel};
use lightseek_runtime::{ConfigError, Process, Reported, Shutdown, Systemd};
use lightseek_tb3::MotorKind;

/// Drives the TurtleBot3 wheels from `WheelCommand` (Dynamixel Protocol 2.0 on a serial
/// port) and publishes `WheelState`. Zeroes the wheels when commands stop; zero and torque
/// off on exit. Exit codes: 0 clean stop, 2 bad config, 3 serial port/device failure at
/// startup, 4 bus error.
#[derive(Debug, Parser)]
#[command(name = "motor-bridge", version)]
pub struct Cli {
    /// TOML config file (every key optional; see README).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Serial port (config `serial.port`, default /dev/opencr).
    #[arg(long, value_name = "PATH")]
    pub port: Option<PathBuf>,
    /// Device on the port: opencr or xl430 (config `mode`, default opencr).
    #[arg(long, value_name = "KIND")]
    pub mode: Option<MotorKind>,
    /// Bus service prefix (config `bus.prefix`, default lightseek).
    #[arg(long, value_name = "PREFIX")]
    pub prefix: Option<BusPrefix>,
    /// Zero the wheels when the newest command is older than this (config `cmd_timeout_ms`, default 200).
    #[arg(long, value_name = "MS")]
    pub cmd_timeout_ms: Option<u64>,
    /// tracing filter, e.g. info or debug (config `log_level`; RUST_LOG wins).
    #[arg(long, value_name = "FILTER")]
    pub log_level: Option<LogLevel>,
}

/// The bridge for the runtime's process skeleton.
#[derive(Debug)]
pub struct MotorBridge;

impl Process for MotorBridge {
    type Cli = Cli;
    type Config = Config;
    type Valid = Settings;
    /// `bridge::run` logs its own failures and returns the exit code.
    type Error = Reported;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut Config, cli: &Cli) {
        config.apply(Overrides {
            port: cli.port.clone(),
            mode: cli.mode,
            prefix: cli.prefix.clone(),
            cmd_timeout_ms: cli.cmd_timeout_ms,
            log_level: cli.log_level.clone(),
        });
    }

    fn validate(config: Config, _cli: &Cli) -> Result<Settings, ConfigError> {
        config.validate()
    }

    fn log_level(settings: &Settings) -> &str {
        &settings.log_level
    }

    fn run(settings: Settings, shutdown: &Shutdown, _systemd: &mut Systemd) -> Result<(), Reported> {
        crate::bridge::run(&settings, shutdown).into_result()
    }
}
