//! Command line. Every flag overrides the config file key named in its help.

use std::path::PathBuf;

use clap::Parser;
use lightseek_runtime::config::{BusPrefix, LogLevel};

/// Reads the light-sensor board's `$LUX` lines from a serial port and publishes each
/// valid sample as `LightSample` on `<prefix>/light`, plus `Health` on
/// `<prefix>/health/sensor_driver`.
///
/// Exit codes: 0 clean stop (SIGINT/SIGTERM), 2 bad config or command line, 3 serial port
/// missing, busy or failing at startup, 4 bus (iceoryx2) error.
#[derive(Debug, Clone, Default, PartialEq, Parser)]
#[command(name = "sensor-driver", version)]
pub struct Cli {
    /// TOML config file; every key is optional (see README.md for the keys and defaults).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Serial port of the sensor board [serial.port, default /dev/lightsensor].
    #[arg(long, value_name = "PATH")]
    pub port: Option<String>,
    /// Baud rate [serial.baud, default 115200].
    #[arg(long, value_name = "BAUD")]
    pub baud: Option<u32>,
    /// Bus service prefix [bus.prefix, default lightseek].
    #[arg(long, value_name = "PREFIX")]
    pub prefix: Option<BusPrefix>,
    /// Largest accepted sample value; larger ones are rejected [parser.max_value, default 100000].
    #[arg(long, value_name = "VALUE")]
    pub max_value: Option<f64>,
    /// At startup, keep retrying a missing or busy port instead of exiting with code 3.
    #[arg(long)]
    pub wait_for_port: bool,
    /// Log level: off, error, warn, info, debug or trace; RUST_LOG overrides it [log_level, default info].
    #[arg(long, value_name = "LEVEL")]
    pub log_level: Option<LogLevel>,
}
