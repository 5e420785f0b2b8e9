//! The driver's loop as a sans-IO state machine: [`DriverNode::poll`] is one pass of the
//! loop at the time it is given, and says when it wants the next. It owns every timing
//! decision of the process (reconnect backoff, silence detection, health and stats cadence,
//! how long the host may wait), so the real host (`app.rs`, CLOCK_MONOTONIC and a tty) and
//! the deterministic harness (virtual time, an in-memory port) run the same code.

use lightseek_device::Backoff;
use lightseek_runtime::Wake;
use tracing::{info, warn};

use crate::config::Settings;
use crate::driver::Driver;
use crate::health::{LinkState, health_record};
use crate::link::OpenPortError;
use crate::ports::DriverPorts;

/// Longest wait while no port is open, so the host sees a stop request promptly.
pub const MAX_IDLE_WAIT_NS: u64 = 50_000_000;
/// Period of the statistics line in the log.
pub const STATS_LOG_PERIOD_NS: u64 = 10_000_000_000;

/// What a poll asks of the host.
#[derive(Debug)]
pub enum DriverPoll {
    /// Poll again as the wake says.
    Wake(Wake),
    /// The start is done: the port is open, or waiting for it was asked for. The process is
    /// serving from here (the real host sends READY); poll again as the wake says.
    Ready(Wake),
    /// The port could not be opened at start and waiting for it was not asked for: the
    /// `Stopping` record is out, the process ends (exit code 3). Later polls do nothing.
    Exit(OpenPortError),
}

impl DriverPoll {
    /// The wake, unless the node ended.
    pub fn wake(&self) -> Option<Wake> {
        match self {
            Self::Wake(w) | Self::Ready(w) => Some(*w),
            Self::Exit(_) => None,
        }
    }
}

/// Where the node is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Nothing done yet: the first poll publishes `Starting` and opens the port.
    Start,
    /// Started; the next poll publishes the first state and sets the schedules.
    Ready,
    /// The loop.
    Serving,
    /// Exited at start or stopped.
    Done,
}

/// The sensor driver's loop: link, parser, sample mapping, health and stats.
#[derive(Debug)]
pub struct DriverNode {
    driver: Driver,
    phase: Phase,
    wait_for_port: bool,
    health_period_ns: u64,
    read_timeout_ns: u64,
    last_state: LinkState,
    next_health_ns: u64,
    next_stats_ns: u64,
    health_failures: u64,
}

impl DriverNode {
    /// A node that has opened nothing; `now_ns` is the host's time now. The first
    /// [`poll`](Self::poll) starts it.
    pub fn new(settings: &Settings, now_ns: u64) -> Self {
        let backoff = Backoff::from_ms(settings.reconnect_min_ms(), settings.reconnect_max_ms());
        let health_period_ns = settings.health_period_ms().saturating_mul(1_000_000);
        Self {
            driver: Driver::new(settings.parser(), backoff),
            phase: Phase::Start,
            wait_for_port: settings.wait_for_port(),
            health_period_ns,
            read_timeout_ns: settings.read_timeout_ms().saturating_mul(1_000_000),
            last_state: LinkState::Starting,
            next_health_ns: now_ns.saturating_add(health_period_ns),
            next_stats_ns: now_ns.saturating_add(STATS_LOG_PERIOD_NS),
            health_failures: 0,
        }
    }

    /// One pass of the loop at `now_ns`. The first poll publishes `Starting` and opens the
    /// port ([`DriverPoll::Ready`] or [`DriverPoll::Exit`]); the next publishes the first
    /// state; every later one reads what the port has (or attempts a due reconnect),
    /// publishes what completes, logs link transitions, and publishes health on a state
    /// change or when due and the stats line when due.
    pub fn poll<P: DriverPorts>(&mut self, now_ns: u64, ports: &mut P) -> DriverPoll {
        match self.phase {
            Phase::Start => self.start(now_ns, ports),
            Phase::Ready => {
                self.last_state = self.driver.link_state(now_ns);
                self.publish_health(self.last_state, ports);
                self.next_health_ns = now_ns.saturating_add(self.health_period_ns);
                self.next_stats_ns = now_ns.saturating_add(STATS_LOG_PERIOD_NS);
                self.phase = Phase::Serving;
                DriverPoll::Wake(self.serve(now_ns, ports))
            }
            Phase::Serving => DriverPoll::Wake(self.serve(now_ns, ports)),
            Phase::Done => DriverPoll::Wake(Wake::at(u64::MAX)),
        }
    }

    fn start<P: DriverPorts>(&mut self, now_ns: u64, ports: &mut P) -> DriverPoll {
        self.publish_health(LinkState::Starting, ports);
        if let Err(e) = self.driver.try_connect(now_ns, ports) {
            if !self.wait_for_port {
                self.publish_health(LinkState::Stopping, ports);
                self.phase = Phase::Done;
                return DriverPoll::Exit(e);
            }
            info!("{e}; waiting for it (--wait-for-port)");
        }
        self.phase = Phase::Ready;
        DriverPoll::Ready(Wake::at(now_ns))
    }

    /// The loop's body; returns when to come back.
    fn serve<P: DriverPorts>(&mut self, now_ns: u64, ports: &mut P) -> Wake {
        // Whatever it did (read, attempt, or nothing due), the checks below follow.
        self.driver.step(now_ns, ports);
        let state = self.driver.link_state(now_ns);
        match (self.last_state, state) {
            (LinkState::Connected, LinkState::Silent) => {
                warn!("no valid light sample for 1 s although the port is open (device hung or silent?)");
            }
            (LinkState::Silent, LinkState::Connected) => info!("light samples arriving again"),
            _ => {}
        }
        if state != self.last_state || now_ns >= self.next_health_ns {
            self.publish_health(state, ports);
            self.last_state = state;
            self.next_health_ns = now_ns.saturating_add(self.health_period_ns);
        }
        if now_ns >= self.next_stats_ns {
            self.log_stats();
            self.next_stats_ns = now_ns.saturating_add(STATS_LOG_PERIOD_NS);
        }
        self.next_wake(now_ns, state)
    }

    /// Connected: input or the read timeout (the idle pass that bounds how late a stop is
    /// seen), whichever is first. Disconnected: the next attempt, at most
    /// [`MAX_IDLE_WAIT_NS`] away. Either way no later than the next health record, the next
    /// stats line, or the moment an open port turns silent.
    fn next_wake(&self, now_ns: u64, state: LinkState) -> Wake {
        let due_ns = self.next_health_ns.min(self.next_stats_ns);
        match self.driver.next_attempt_ns() {
            None => {
                let mut at_ns = now_ns.saturating_add(self.read_timeout_ns).min(due_ns);
                if state == LinkState::Connected {
                    // Silent is "past" the deadline (see `Driver::link_state`).
                    at_ns = at_ns.min(self.driver.silent_after_ns().saturating_add(1));
                }
                Wake::at_or_input(at_ns.max(now_ns))
            }
            Some(attempt_ns) => {
                Wake::at(attempt_ns.min(now_ns.saturating_add(MAX_IDLE_WAIT_NS)).min(due_ns).max(now_ns))
            }
        }
    }

    /// The stop sequence at `now_ns`: closes the port, publishes `Stopping`, logs the
    /// stats. Later polls do nothing.
    pub fn stop<P: DriverPorts>(&mut self, _now_ns: u64, ports: &mut P) {
        self.driver.close(ports);
        self.publish_health(LinkState::Stopping, ports);
        self.log_stats();
        self.phase = Phase::Done;
    }

    /// Publishes one health record stamped with the host's clock, warning once if the bus
    /// refuses them.
    fn publish_health<P: DriverPorts>(&mut self, state: LinkState, ports: &mut P) {
        let t_ns = ports.now_ns();
        let record = health_record(state, t_ns, self.driver.counters(), self.driver.parser_stats());
        if let Err(e) = ports.send_health(record) {
            if self.health_failures == 0 {
                warn!("cannot publish health: {e}");
            }
            self.health_failures = self.health_failures.saturating_add(1);
        }
    }

    fn log_stats(&self) {
        let c = self.driver.counters();
        let p = self.driver.parser_stats();
        info!(
            connected = self.driver.is_connected(),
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

    /// The link state as of the last poll.
    pub fn link_state(&self) -> LinkState {
        self.last_state
    }

    /// The driver inside (counters, parser stats, pending flags).
    pub fn driver(&self) -> &Driver {
        &self.driver
    }
}
