//! The process: the runtime's [`Process`] for the driver (CLI, config, validation) and the
//! main loop with its health records and statistics.

use std::path::Path;
use std::time::Duration;

use lightseek_bus::monotonic_ns;
use lightseek_runtime::{ConfigError, Process, Shutdown, Systemd};
use tracing::{info, warn};

use crate::backoff::Backoff;
use crate::bus::BusPorts;
use crate::cli::Cli;
use crate::config::{FileConfig, Settings};
use crate::driver::{Driver, Step};
use crate::error::RunError;
use crate::health::{LinkState, health_record};
use crate::link::SerialOpener;
use crate::sink::Sink;

/// Longest sleep while waiting for a reconnect attempt, so a stop request is seen promptly.
const MAX_IDLE_SLEEP_NS: u64 = 50_000_000;
/// Period of the statistics line in the log.
const STATS_LOG_PERIOD_NS: u64 = 10_000_000_000;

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

/// The driver after validation: opens the bus and the port, serves until `shutdown`.
/// READY goes out once the port is open (or waiting for it was asked for).
pub fn run(settings: &Settings, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), RunError> {
    let mut bus = BusPorts::open(settings.names())?;
    let opener = SerialOpener::new(settings.port(), settings.baud(), settings.read_timeout_ms());
    let backoff = Backoff::new(settings.reconnect_min_ms(), settings.reconnect_max_ms());
    let mut driver = Driver::new(opener, settings.parser(), backoff, monotonic_ns);
    let mut health = HealthPublisher::default();
    health.publish(&mut bus, LinkState::Starting, &driver);

    let connected = driver.try_connect();
    if let Err(e) = connected {
        if !settings.wait_for_port() {
            health.publish(&mut bus, LinkState::Stopping, &driver);
            return Err(e.into());
        }
        info!("{e}; waiting for it (--wait-for-port)");
    }
    // Serving: either the port is open, or waiting for it was asked for.
    systemd.ready();
    info!(port = settings.port(), prefix = settings.names().prefix(), "sensor driver running");

    let health_period_ns = settings.health_period_ms().saturating_mul(1_000_000);
    let mut last_state = driver.link_state();
    health.publish(&mut bus, last_state, &driver);
    let mut next_health_ns = monotonic_ns().saturating_add(health_period_ns);
    let mut next_stats_ns = monotonic_ns().saturating_add(STATS_LOG_PERIOD_NS);

    while !shutdown.requested() {
        if let Step::Waiting { until_ns } = driver.step(&mut bus) {
            let wait_ns = until_ns.saturating_sub(monotonic_ns()).min(MAX_IDLE_SLEEP_NS);
            std::thread::sleep(Duration::from_nanos(wait_ns));
        }
        let now_ns = monotonic_ns();
        let state = driver.link_state();
        match (last_state, state) {
            (LinkState::Connected, LinkState::Silent) => {
                warn!("no valid light sample for 1 s although the port is open (device hung or silent?)");
            }
            (LinkState::Silent, LinkState::Connected) => info!("light samples arriving again"),
            _ => {}
        }
        if state != last_state || now_ns >= next_health_ns {
            health.publish(&mut bus, state, &driver);
            last_state = state;
            next_health_ns = now_ns.saturating_add(health_period_ns);
        }
        if now_ns >= next_stats_ns {
            log_stats(&driver);
            next_stats_ns = now_ns.saturating_add(STATS_LOG_PERIOD_NS);
        }
        // The loop itself is alive whether or not the device is: a restart would not bring
        // the device back, so the watchdog is fed either way.
        systemd.keep_alive();
    }

    info!("stopping");
    systemd.stopping();
    driver.close();
    health.publish(&mut bus, LinkState::Stopping, &driver);
    log_stats(&driver);
    Ok(())
}

/// Publishes health records, warning once if the bus refuses them.
#[derive(Debug, Default)]
struct HealthPublisher {
    failures: u64,
}

impl HealthPublisher {
    fn publish<S: Sink, O: crate::link::Opener>(&mut self, sink: &mut S, state: LinkState, driver: &Driver<O>) {
        let record = health_record(state, monotonic_ns(), driver.counters(), driver.parser_stats());
        if let Err(e) = sink.health(record) {
            if self.failures == 0 {
                warn!("cannot publish health: {e}");
            }
            self.failures = self.failures.saturating_add(1);
        }
    }
}

fn log_stats<O: crate::link::Opener>(driver: &Driver<O>) {
    let c = driver.counters();
    let p = driver.parser_stats();
    info!(
        connected = driver.is_connected(),
        bytes = p.bytes,
        samples_published = c.samples_published,
        rejected = p.rejected_total(),
        bad_checksum = p.bad_checksum,
        device_errors = p.device_errors,
        gaps = p.gaps,
        missed = p.missed,
        resets = p.resets(),
        reconnects = c.reconnects,
        read_errors = c.read_errors,
        publish_errors = c.publish_errors,
        "stats"
    );
}
