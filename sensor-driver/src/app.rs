//! The process: CLI and config, logging, signals, bus, port, main loop, exit code.

use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use lightseek_bus::monotonic_ns;
use lightseek_runtime::{ConfigError, Exit, Shutdown, Systemd, load_config, logging};
use tracing::{error, info, warn};

use crate::backoff::Backoff;
use crate::bus::BusPorts;
use crate::cli::Cli;
use crate::config::{FileConfig, Settings};
use crate::driver::{Driver, Step};
use crate::health::{LinkState, health_record};
use crate::link::SerialOpener;
use crate::sink::Sink;

/// Longest sleep while waiting for a reconnect attempt, so a stop request is seen promptly.
const MAX_IDLE_SLEEP_NS: u64 = 50_000_000;
/// Period of the statistics line in the log.
const STATS_LOG_PERIOD_NS: u64 = 10_000_000_000;

/// Entry point of the binary: parses the command line (clap exits 0 for `--help`, 2 for a
/// bad flag) and runs until SIGINT/SIGTERM.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    run(&cli).into()
}

/// Loads the file named by `--config` (defaults without one), applies the flags, checks.
pub fn load_settings(cli: &Cli) -> Result<Settings, ConfigError> {
    let mut config: FileConfig = load_config(cli.config.as_deref())?;
    config.apply_cli(cli);
    Settings::validate(&config, cli.wait_for_port)
}

/// The whole process after argument parsing; the returned code says how it ended.
pub fn run(cli: &Cli) -> Exit {
    let settings = match load_settings(cli) {
        Ok(s) => s,
        Err(e) => {
            // Logging is not set up yet (its level is part of the config).
            eprintln!("sensor-driver: {e}");
            return Exit::Config;
        }
    };
    logging::init(&settings.log_level);
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => {
            error!("{e}");
            return Exit::Fault;
        }
    };
    let mut bus = match BusPorts::open(&settings.names) {
        Ok(b) => b,
        Err(e) => {
            error!("{e}");
            return Exit::Bus;
        }
    };
    let opener = SerialOpener::new(&settings.port, settings.baud, settings.read_timeout_ms);
    let backoff = Backoff::new(settings.reconnect_min_ms, settings.reconnect_max_ms);
    let mut driver = Driver::new(opener, settings.parser, backoff, monotonic_ns);
    let mut health = HealthPublisher::default();
    health.publish(&mut bus, LinkState::Starting, &driver);

    let mut systemd = Systemd::from_env();
    let connected = driver.try_connect();
    if let Err(e) = connected {
        if !settings.wait_for_port {
            error!("{e}");
            health.publish(&mut bus, LinkState::Stopping, &driver);
            return Exit::Device;
        }
        info!("{e}; waiting for it (--wait-for-port)");
    }
    // Serving: either the port is open, or waiting for it was asked for.
    systemd.ready();
    info!(port = settings.port, prefix = settings.names.prefix(), "sensor driver running");

    let health_period_ns = settings.health_period_ms.saturating_mul(1_000_000);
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
    Exit::Ok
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
