//! ros2-bridge as a [`lightseek_runtime::Process`]: its command line and the skeleton around
//! [`crate::run::run`].

use std::path::{Path, PathBuf};

use clap::Parser;
use lightseek_ros2::config::{Config, Valid};
use lightseek_runtime::config::{BusPrefix, LogLevel};
use lightseek_runtime::{ConfigError, Process, Reported, Shutdown, Systemd};

/// lightseek on ROS 2: publishes /odom, /tf, /joint_states, /illuminance, /battery_state
/// and /diagnostics from the bus; when enabled, takes /cmd_vel as manual commands and
/// offers start/pause/resume (std_srvs/Trigger). Exit codes: 0 clean stop, 2 bad config,
/// 4 bus error, 5 DDS error.
#[derive(Debug, Parser)]
#[command(name = "ros2-bridge", version)]
pub struct Cli {
    /// TOML config file (every key optional; deploy/config/ros2.toml).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Bus service prefix (config `bus.prefix`).
    #[arg(long, value_name = "PREFIX")]
    pub prefix: Option<BusPrefix>,
    /// DDS domain (config `ros.domain_id`; else ROS_DOMAIN_ID, else 0).
    #[arg(long, value_name = "ID")]
    pub domain_id: Option<u16>,
    /// ROS namespace (config `ros.namespace`).
    #[arg(long, value_name = "NS")]
    pub namespace: Option<String>,
    /// tracing filter (config `log_level`; RUST_LOG wins).
    #[arg(long, value_name = "FILTER")]
    pub log_level: Option<LogLevel>,
}

/// The bridge for the runtime's process skeleton.
#[derive(Debug)]
pub struct Ros2Bridge;

impl Process for Ros2Bridge {
    type Cli = Cli;
    type Config = Config;
    type Valid = Valid;
    /// `run` logs its own failures and returns the exit code.
    type Error = Reported;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut Config, cli: &Cli) {
        if let Some(p) = &cli.prefix {
            config.bus.prefix = p.clone();
        }
        if let Some(d) = cli.domain_id {
            config.ros.domain_id = Some(d);
        }
        if let Some(ns) = &cli.namespace {
            config.ros.namespace = ns.clone();
        }
        if let Some(l) = &cli.log_level {
            config.log_level = l.clone();
        }
    }

    fn validate(config: Config, _cli: &Cli) -> Result<Valid, ConfigError> {
        config.validate(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
    }

    fn log_level(v: &Valid) -> &str {
        &v.log_level
    }

    fn run(v: Valid, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), Reported> {
        crate::run::run(&v, shutdown, systemd).into_result()
    }
}
