//! lightseekd as a [`lightseek_runtime::Process`]: the skeleton loads the file, applies the
//! flags, validates, sets up logging and signals, and maps the run's error to an exit code.

use std::path::Path;

use lightseek_runtime::{ConfigError, Process, Shutdown, Systemd};

use crate::config::{Cli, DaemonConfig};
use crate::run::{DaemonError, run};
use crate::valid::ValidDaemonConfig;

/// The control daemon.
#[derive(Debug)]
pub struct Lightseekd;

impl Process for Lightseekd {
    type Cli = Cli;
    type Config = DaemonConfig;
    type Valid = ValidDaemonConfig;
    type Error = DaemonError;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut DaemonConfig, cli: &Cli) {
        config.apply_cli(cli);
    }

    fn validate(config: DaemonConfig, _cli: &Cli) -> Result<ValidDaemonConfig, ConfigError> {
        config.validate().map_err(ConfigError::from)
    }

    fn log_level(valid: &ValidDaemonConfig) -> &str {
        valid.log_level()
    }

    fn run(valid: ValidDaemonConfig, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), DaemonError> {
        run(&valid, shutdown, systemd)
    }
}
