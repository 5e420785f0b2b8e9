//! fleet-link as a [`lightseek_runtime::Process`]: its command line and the skeleton around
//! [`crate::run::run`].

use std::path::{Path, PathBuf};

use clap::Parser;
use lightseek_runtime::config::{BusPrefix, LogLevel};
use lightseek_runtime::{ConfigError, Process, Reported, Shutdown, Systemd};

use lightseek_fleet::config::{Config, Valid};
use serde::Deserialize;

/// The file for the process skeleton: the link's [`Config`] (lightseek-fleet's, pure, so that
/// `lightseek check-config` applies the same rules), with no `[rt]`.
#[derive(Debug, Default, Deserialize)]
#[serde(transparent)]
pub struct FileConfig(pub Config);

impl lightseek_runtime::config::CommonSection for FileConfig {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        None
    }
}

/// The fleet link: this robot's fleet message out over Zenoh, the other robots' in, checked,
/// onto `<prefix>/fleet_peer`. Read-only: it publishes nothing a motor listens to. Exit
/// codes: 0 clean stop, 2 bad config, 4 bus error, 5 network error. `fleet-link status`
/// shows the fleet from any machine (see its `--help`).
#[derive(Debug, Parser)]
#[command(name = "fleet-link", version)]
pub struct Cli {
    /// TOML config file (deploy/config/fleet-link.toml; `robot.id` and the start are needed).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Bus service prefix (config `bus.prefix`).
    #[arg(long, value_name = "PREFIX")]
    pub prefix: Option<BusPrefix>,
    /// This robot's id (config `robot.id`).
    #[arg(long, value_name = "ID")]
    pub robot_id: Option<u16>,
    /// Endpoints to listen on, replacing `zenoh.listen` (repeat the flag).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// Endpoints to connect to, replacing `zenoh.connect` (repeat the flag).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// tracing filter (config `log_level`; RUST_LOG wins).
    #[arg(long, value_name = "FILTER")]
    pub log_level: Option<LogLevel>,
}

/// The link for the runtime's process skeleton.
#[derive(Debug)]
pub struct FleetLink;

impl Process for FleetLink {
    type Cli = Cli;
    type Config = FileConfig;
    type Valid = Valid;
    /// `run` logs its own failures and returns the exit code.
    type Error = Reported;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(FileConfig(config): &mut FileConfig, cli: &Cli) {
        if let Some(p) = &cli.prefix {
            config.bus.prefix = p.clone();
        }
        if let Some(id) = cli.robot_id {
            config.robot.id = id;
        }
        if !cli.listen.is_empty() {
            config.zenoh.listen = cli.listen.clone();
        }
        if !cli.connect.is_empty() {
            config.zenoh.connect = cli.connect.clone();
        }
        if let Some(l) = &cli.log_level {
            config.log_level = l.clone();
        }
    }

    fn validate(FileConfig(config): FileConfig, _cli: &Cli) -> Result<Valid, ConfigError> {
        config.validate()
    }

    fn log_level(v: &Valid) -> &str {
        &v.log_level
    }

    fn run(v: Valid, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), Reported> {
        crate::run::run(&v, shutdown, systemd).into_result()
    }
}
