//! `tb3-sim`: see the library crate and README.md.

use std::path::Path;
use std::process::ExitCode;

use lightseek_runtime::{ConfigError, Exit, ExitReason, Process, Shutdown, Systemd};
use tb3_sim::config::{Cli, Config, FileConfig};
use tb3_sim::world_loop::RunError;

/// The simulator for the runtime's process skeleton.
struct Tb3Sim;

/// The world loop's error with its exit code (a binary cannot implement the runtime's trait
/// for a library type itself).
#[derive(Debug, thiserror::Error)]
#[error(transparent)]
struct SimError(#[from] RunError);

impl ExitReason for SimError {
    fn exit(&self) -> Exit {
        self.0.exit()
    }
}

impl Process for Tb3Sim {
    type Cli = Cli;
    type Config = FileConfig;
    type Valid = Config;
    type Error = SimError;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut FileConfig, cli: &Cli) {
        config.apply_cli(cli);
    }

    fn validate(config: FileConfig, _cli: &Cli) -> Result<Config, ConfigError> {
        config.validate().map_err(ConfigError::other)
    }

    fn log_level(_config: &Config) -> &str {
        "info"
    }

    fn run(config: Config, shutdown: &Shutdown, _systemd: &mut Systemd) -> Result<(), SimError> {
        tb3_sim::world_loop::run(&config, shutdown)?;
        Ok(())
    }
}

fn main() -> ExitCode {
    lightseek_runtime::main::<Tb3Sim>()
}
