//! The bridge's loop as a sans-IO state machine: the host hands it the time and its ports
//! ([`BridgePorts`]) and it answers when it next wants to run ([`Step`]). It owns every timing
//! decision the process makes: the startup device check (5 attempts, 100 ms apart), a device
//! cycle as soon as a new command arrives but never closer than [`MIN_CYCLE_NS`] to the last,
//! at least one every `period_ns`, the command watchdog, the dead-node scan when the daemon's
//! command is overdue, polling just before the daemon's next command is due, and the reopen
//! backoff. It reads no clock and never sleeps: the real host ([`crate::bridge::run`]) waits
//! on CLOCK_MONOTONIC and iceoryx2, the deterministic harness on its virtual clock.

use lightseek_bus::HealthState;
use lightseek_device::{ConnectError, WheelDrive};
use lightseek_runtime::{Exit, ProducerWatch, Wake};
use tracing::{debug, error, info};

use crate::config::Settings;
use crate::cycle::{Connection, DeviceCycle};
use crate::ports::BridgePorts;
use crate::spin::{CommandGrid, SPIN_AFTER_NS, SpinLead};
use crate::transport::Transport;

pub use crate::cycle::{BACKOFF_MAX_NS, BACKOFF_START_NS, HEALTH_PERIOD_NS};

/// Startup: how often to try the device before giving up (it may still be booting).
pub const CONNECT_ATTEMPTS: u32 = 5;
/// Startup: the wait between the end of a failed device check and the next.
pub const CONNECT_RETRY_NS: u64 = 100_000_000;
/// Shortest idle time between the end of one device cycle and the start of the next, however
/// fast commands come: a runaway publisher cannot flood the serial bus.
pub const MIN_CYCLE_NS: u64 = 2_000_000;
/// Longest single wait for a command, so a stop request is seen promptly.
pub const MAX_WAIT_NS: u64 = 50_000_000;
/// Commands overdue by at least this much (and a quarter interval) trigger a dead-node scan:
/// the daemon's wake-up jitter on a loaded machine stays below it.
pub const OVERDUE_SLACK_NS: u64 = 2_000_000;
/// Commands closer together than this are not polled for (at 1 kHz polling would take 40 %
/// of a core); above it polling costs at most 10 %.
pub const MIN_SPIN_INTERVAL_NS: u64 = 4_000_000;

/// What the host does after a poll.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Wait as this says, then poll again (a `Wake::at` in the past: poll again at once).
    Wake(Wake),
    /// The device never came up: exit with this code; there is nothing to stop.
    Failed(Exit),
    /// Serving ended (stop requested, or the bus failed): run [`BridgeNode::stop`], then exit
    /// with this code.
    Stop(Exit),
}

/// Where the node is in its life.
enum Phase {
    /// Nothing done yet: Starting health, open the port, first device check.
    Opening,
    /// Device check number `attempt` (from 1) is due at `at_ns`.
    Connecting { attempt: u32, at_ns: u64 },
    /// Serving commands.
    Serving(Schedule),
    /// The device never came up.
    Failed(Exit),
    /// Serving ended; the shutdown sequence has run once `stopped`.
    Ended { exit: Exit, stopped: bool },
}

/// The serving loop's timing state across polls.
#[derive(Debug)]
struct Schedule {
    /// A cycle is due by then even without a command (0: at once).
    next_cycle_ns: u64,
    /// When the last cycle ended.
    last_cycle_ns: Option<u64>,
    /// Something new waits to be written.
    pending: bool,
    /// The daemon's rhythm: once its command is overdue, ask whether it died.
    daemon: ProducerWatch,
    spin_lead: SpinLead,
    grid: CommandGrid,
    /// Polls for a command, and those that a command came during.
    polls: u64,
    caught: u64,
    /// The last poll asked to spin: the next one counts whether a command came.
    spun: bool,
    /// The last poll asked for a timed wait until then: a wait that ran out teaches the lead.
    waited_until_ns: Option<u64>,
}

impl Schedule {
    /// Serving starts with a cycle at once.
    fn new() -> Self {
        Self {
            next_cycle_ns: 0,
            last_cycle_ns: None,
            pending: false,
            daemon: ProducerWatch::new(OVERDUE_SLACK_NS),
            spin_lead: SpinLead::default(),
            grid: CommandGrid::default(),
            polls: 0,
            caught: 0,
            spun: false,
            waited_until_ns: None,
        }
    }
}

/// The motor bridge's loop over a device on transport `T`.
pub struct BridgeNode<T: Transport> {
    period_ns: u64,
    cmd_timeout_ns: u64,
    spin: bool,
    device: DeviceCycle<T>,
    phase: Phase,
}

impl<T: Transport> BridgeNode<T> {
    /// A bridge for `settings` whose port is not open yet: the first poll opens it (through
    /// [`BridgePorts::open_transport`]) and checks the device. `now_ns` is when it was made
    /// (nothing depends on it: the first poll does everything).
    pub fn new(settings: &Settings, _now_ns: u64) -> Self {
        Self {
            period_ns: settings.period_ns,
            cmd_timeout_ns: settings.cmd_timeout_ns,
            spin: settings.spin,
            device: DeviceCycle::new(settings),
            phase: Phase::Opening,
        }
    }

    /// Runs what is due at `now_ns` and says when to run again.
    pub fn poll(&mut self, now_ns: u64, ports: &mut impl BridgePorts<Transport = T>) -> Step {
        match &mut self.phase {
            Phase::Opening => {
                self.device.publish_health(ports, HealthState::Starting);
                match ports.open_transport() {
                    Ok(t) => {
                        self.device.driver_mut().link_mut().replace_transport(Some(t));
                        self.connect(1, now_ns, ports)
                    }
                    Err(e) => {
                        error!("cannot open serial port {}: {e}", self.device.port());
                        self.phase = Phase::Failed(Exit::Device);
                        Step::Failed(Exit::Device)
                    }
                }
            }
            Phase::Connecting { attempt, at_ns } if now_ns >= *at_ns => {
                let attempt = *attempt;
                self.connect(attempt, now_ns, ports)
            }
            Phase::Connecting { at_ns, .. } => Step::Wake(Wake::at(*at_ns)),
            Phase::Serving(_) => self.serve(now_ns, ports),
            Phase::Failed(exit) => Step::Failed(*exit),
            Phase::Ended { exit, .. } => Step::Stop(*exit),
        }
    }

    /// The shutdown sequence after [`Step::Stop`] (or at any time while serving): zero and
    /// torque off if the port is open, the final WheelState (TORQUE_OFF if the device took
    /// both), and a Stopping Health record. Runs once; before serving it does nothing (a
    /// device that never came up was never driven).
    pub fn stop(&mut self, ports: &mut impl BridgePorts<Transport = T>) {
        let exit = match self.phase {
            Phase::Serving(_) => Exit::Ok,
            Phase::Ended { exit, stopped: false } => exit,
            _ => return,
        };
        let torque_off = self.device.stop_device();
        let b = self.device.battery_counters();
        if b != crate::cycle::BatteryCounters::default() {
            info!(
                published = b.published,
                read_errors = b.read_errors,
                publish_errors = b.publish_errors,
                charge_clamped = b.charge_clamped,
                "battery"
            );
        }
        self.device.publish_final(ports, torque_off);
        self.device.publish_health(ports, HealthState::Stopping);
        self.phase = Phase::Ended { exit, stopped: true };
    }

    /// True while serving commands (after the device check, before the end).
    pub fn is_serving(&self) -> bool {
        matches!(self.phase, Phase::Serving(_))
    }

    /// True while the port is closed and being reopened with backoff.
    pub fn is_reconnecting(&self) -> bool {
        self.is_serving() && matches!(self.device.connection(), Connection::Down { .. })
    }

    /// The eight Health counters (docs/bus.md's motor-bridge slots).
    pub fn counters(&self) -> [u64; 8] {
        self.device.counters()
    }

    /// Device check number `attempt`; on failure either the next attempt is scheduled
    /// [`CONNECT_RETRY_NS`] after this one ended, or startup gives up.
    fn connect(&mut self, attempt: u32, now_ns: u64, ports: &mut impl BridgePorts<Transport = T>) -> Step {
        let mode = self.device.mode();
        match self.device.driver_mut().connect(false) {
            Ok(()) => {
                info!(
                    "{} on {} ready: period {} ms, command timeout {} ms",
                    mode.name(),
                    self.device.port(),
                    self.period_ns / 1_000_000,
                    self.cmd_timeout_ns / 1_000_000
                );
                ports.ready();
                self.phase = Phase::Serving(Schedule::new());
                Step::Wake(Wake::at(now_ns))
            }
            Err(e) => {
                let give_up = matches!(e, ConnectError::WrongModel { .. })
                    || attempt >= CONNECT_ATTEMPTS
                    || ports.stop_requested();
                if give_up {
                    error!("{} on serial port {} failed its device check: {e}", mode.name(), self.device.port());
                    self.phase = Phase::Failed(Exit::Device);
                    return Step::Failed(Exit::Device);
                }
                debug!("device check attempt {attempt} failed: {e}");
                let at_ns = ports.now_ns().saturating_add(CONNECT_RETRY_NS);
                self.phase = Phase::Connecting { attempt: attempt + 1, at_ns };
                Step::Wake(Wake::at(at_ns))
            }
        }
    }

    /// One turn of the serving loop: take what arrived, scan for a dead daemon when its
    /// command is overdue, run a cycle when one is due, else say how to wait.
    fn serve(&mut self, now_ns: u64, ports: &mut impl BridgePorts<Transport = T>) -> Step {
        let Phase::Serving(s) = &mut self.phase else { return Step::Wake(Wake::at(now_ns)) };
        if ports.stop_requested() {
            info!(
                polls = s.polls,
                caught = s.caught,
                lead_us = s.spin_lead.lead_ns() / 1000,
                "stop requested (polls for a command, and those it arrived during)"
            );
            return self.end(Exit::Ok);
        }
        let taken = match self.device.take_commands(ports, now_ns) {
            Ok(t) => t,
            Err(e) => {
                error!("command subscription failed, stopping: {e}");
                return self.end(Exit::Bus);
            }
        };
        if let Some(until_ns) = s.waited_until_ns.take()
            && taken.no_events
        {
            // Timed out: how late this machine wakes us sets the next lead.
            s.spin_lead.woke(until_ns, now_ns);
        }
        if std::mem::take(&mut s.spun) && taken.received {
            s.caught += 1;
        }
        s.pending |= taken.fresh;
        let daemon = &mut s.daemon;
        if let Some(t_ns) = taken.new_command {
            // The daemon's publish stamp: its rhythm without our wake-up's jitter.
            let published_ns = t_ns.min(now_ns);
            daemon.arrived(published_ns);
            s.grid.published(published_ns, daemon.interval_ns());
        }
        if !s.pending && daemon.scan_due(now_ns) {
            let dead = ports.scan_dead_nodes();
            daemon.scanned(now_ns, dead);
            if dead > 0 {
                // The scan sent the dead publisher's event to our listener: take it now.
                debug!("dead-node scan cleaned up {dead} node(s)");
                return Step::Wake(Wake::at(now_ns));
            }
        }
        let earliest_ns = s.last_cycle_ns.map_or(0, |t| t.saturating_add(MIN_CYCLE_NS));
        if (s.pending && now_ns >= earliest_ns) || now_ns >= s.next_cycle_ns {
            s.pending = false;
            s.next_cycle_ns = now_ns.saturating_add(self.period_ns);
            let decision = self.device.decide(now_ns);
            let healthy = match self.device.connection() {
                Connection::Up => self.device.cycle(&decision, now_ns),
                Connection::Down { .. } => {
                    self.device.try_reconnect(now_ns, ports);
                    false
                }
            };
            // The gap counts from the end of the cycle: the serial line gets a rest however
            // long the transactions took.
            s.last_cycle_ns = Some(ports.now_ns());
            if let Err(e) = self.device.publish(ports, &decision, healthy) {
                error!("cannot publish, stopping: {e}");
                return self.end(Exit::Bus);
            }
            // Off the wheels' path, after their state went out; its failures stop nothing.
            if self.device.battery(ports, healthy, now_ns) {
                s.last_cycle_ns = Some(ports.now_ns());
            }
            if healthy {
                ports.keep_alive();
            }
            return Step::Wake(Wake::at(now_ns));
        }
        if s.pending {
            // A command came in too soon after the last cycle: hold it until allowed.
            return Step::Wake(Wake::at(earliest_ns.min(s.next_cycle_ns)));
        }
        // The daemon's next command is due at `due`: be awake just before, then poll.
        let rhythmic = daemon.interval_ns().is_some_and(|i| i >= MIN_SPIN_INTERVAL_NS);
        let due = s.grid.due_ns().filter(|_| self.spin && rhythmic);
        let lead_ns = s.spin_lead.lead_ns();
        if let Some(due) = due
            && now_ns + lead_ns >= due
            && now_ns < due + SPIN_AFTER_NS
        {
            s.polls += 1;
            s.spun = true;
            return Step::Wake(Wake::spin_until(due + SPIN_AFTER_NS));
        }
        let mut until_ns = daemon.scan_at_ns().map_or(s.next_cycle_ns, |t| t.min(s.next_cycle_ns));
        if let Some(due) = due.filter(|d| d.saturating_sub(lead_ns) > now_ns) {
            until_ns = until_ns.min(due - lead_ns);
        }
        let wake_ns = now_ns + until_ns.saturating_sub(now_ns).min(MAX_WAIT_NS);
        s.waited_until_ns = Some(wake_ns);
        Step::Wake(Wake::at_or_input(wake_ns))
    }

    fn end(&mut self, exit: Exit) -> Step {
        self.phase = Phase::Ended { exit, stopped: false };
        Step::Stop(exit)
    }
}

#[cfg(test)]
mod tests;
