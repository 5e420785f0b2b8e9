//! The process: the runtime's [`Process`] for the driver (CLI, config, validation) and the
//! real host of the loop ([`DriverNode`]): the bus, the serial port, CLOCK_MONOTONIC,
//! systemd.

use std::path::Path;

use lightseek_runtime::clock::monotonic_ns;
use lightseek_runtime::{ConfigError, Process, Shutdown, Systemd};
use tracing::info;

use crate::bus::BusPorts;
use crate::cli::Cli;
use crate::config::{FileConfig, Settings};
use crate::error::RunError;
use crate::host::HostPorts;
use crate::link::SerialOpener;
use crate::node::{DriverNode, DriverPoll};

/// The sensor-driver process; the binary's `main` is
/// `lightseek_runtime::main::<SensorDriver>()`.
#[derive(Debug, Clone, Copy)]
pub struct SensorDriver;

impl Process for SensorDriver {
    type Cli = Cli;
    type Config = FileConfig;
    type Valid = Settings;
    type Error = RunError;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut FileConfig, cli: &Cli) {
        config.apply_cli(cli);
    }

    fn validate(config: FileConfig, cli: &Cli) -> Result<Settings, ConfigError> {
        Settings::validate(&config, cli.wait_for_port)
    }

    fn log_level(settings: &Settings) -> &str {
        settings.log_level()
    }

    fn run(settings: Settings, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), RunError> {
        run(&settings, shutdown, systemd)
    }
}

/// The driver after validation: opens the bus, then polls the [`DriverNode`] with
/// CLOCK_MONOTONIC until `shutdown`, waiting between polls as it asks (on the tty's input
/// while the port is open). READY goes out once the port is open (or waiting for it was
/// asked for).
pub fn run(settings: &Settings, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), RunError> {
    let bus = BusPorts::open(settings.names())?;
    let opener = SerialOpener::new(settings.port(), settings.baud(), settings.read_timeout_ms());
    let mut ports = HostPorts::new(bus, opener);
    let mut node = DriverNode::new(settings, monotonic_ns());
    let mut wake = match node.poll(monotonic_ns(), &mut ports) {
        DriverPoll::Exit(e) => return Err(e.into()),
        DriverPoll::Ready(wake) | DriverPoll::Wake(wake) => wake,
    };
    // Serving: either the port is open, or waiting for it was asked for.
    systemd.ready();
    info!(port = settings.port(), prefix = settings.names().prefix(), "sensor driver running");

    while !shutdown.requested() {
        ports.wait(wake);
        match node.poll(monotonic_ns(), &mut ports) {
            DriverPoll::Exit(e) => return Err(e.into()),
            DriverPoll::Ready(next) | DriverPoll::Wake(next) => wake = next,
        }
        // The loop itself is alive whether or not the device is: a restart would not bring
        // the device back, so the watchdog is fed either way.
        systemd.keep_alive();
    }

    info!("stopping");
    systemd.stopping();
    node.stop(monotonic_ns(), &mut ports);
    Ok(())
}
