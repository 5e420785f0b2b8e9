//! tb3-sim as a [`lightseek_runtime::Process`]: the skeleton loads the file, applies the flags,
//! validates, sets up logging and signals, and maps the world loop's error to an exit code.

use std::path::Path;

use lightseek_runtime::{ConfigError, Process, Shutdown, Systemd};

use crate::config::{Cli, Config, FileConfig};
use crate::world_loop::RunError;

/// The simulator.
#[derive(Debug)]
pub struct Tb3Sim;

impl Process for Tb3Sim {
    type Cli = Cli;
    type Config = FileConfig;
    type Valid = Config;
    type Error = RunError;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut FileConfig, cli: &Cli) {
        config.apply_cli(cli);
    }

    fn validate(config: FileConfig, _cli: &Cli) -> Result<Config, ConfigError> {
        config.validate().map_err(ConfigError::from)
    }

    fn log_level(_config: &Config) -> &str {
        "info"
    }

    fn run(config: Config, shutdown: &Shutdown, _systemd: &mut Systemd) -> Result<(), RunError> {
        crate::world_loop::run(&config, shutdown)?;
        Ok(())
    }
}
