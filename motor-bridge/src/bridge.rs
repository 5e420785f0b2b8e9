//! The process: bus ports, the device, and the fixed-period loop that ties them together
//! (newest command -> watchdog/clamp -> device -> WheelState), reconnects, clean shutdown.

use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::{
    Health, HealthState, Ipc, ProcessKind, TopicPublisher, TopicSubscriber, WheelCommand, WheelState, WheelStateFlags,
    create_node,
};
use lightseek_runtime::{Exit, ProducerWatch, Shutdown, Systemd, monotonic_ns, sleep_until_ns};
use tracing::{debug, error, info, warn};

use crate::command::{CommandWatchdog, Decision};
use crate::config::Settings;
use crate::device::{ConnectError, MotorDevice, Readback};
use crate::driver::driver;
use crate::health::{self, BridgeCounters, Status};
use crate::link::{Link, LinkError};
use crate::spin::{CommandGrid, SPIN_AFTER_NS, SpinLead};
use crate::transport::SerialTransport;

/// Health records go out at least this often.
const HEALTH_PERIOD_NS: u64 = 1_000_000_000;
/// Startup: how often to try the device before giving up (it may still be booting).
const CONNECT_ATTEMPTS: u32 = 5;
const CONNECT_RETRY_NS: u64 = 100_000_000;
/// Reopen backoff: first wait and cap.
const BACKOFF_START_NS: u64 = 100_000_000;
const BACKOFF_MAX_NS: u64 = 2_000_000_000;
/// Shortest idle time between the end of one device cycle and the start of the next, however
/// fast commands come: a runaway publisher cannot flood the serial bus.
pub const MIN_CYCLE_NS: u64 = 2_000_000;
/// Longest single wait for a command, so a stop request is seen promptly.
const MAX_WAIT_NS: u64 = 50_000_000;
/// Commands overdue by at least this much (and a quarter interval) trigger a dead-node scan:
/// the daemon's wake-up jitter on a loaded machine stays below it.
const OVERDUE_SLACK_NS: u64 = 2_000_000;
/// Commands closer together than this are not polled for (at 1 kHz polling would take 40 %
/// of a core); above it polling costs at most 10 %.
const MIN_SPIN_INTERVAL_NS: u64 = 4_000_000;

/// The bus side: one subscriber, two publishers, and the node they live on (declared last so
/// it drops last).
struct BusPorts {
    commands: TopicSubscriber<WheelCommand>,
    states: TopicPublisher<WheelState>,
    health: TopicPublisher<Health>,
    node: Node<Ipc>,
}

fn open_bus(settings: &Settings) -> anyhow::Result<BusPorts> {
    let node = create_node("motor-bridge", SignalHandlingMode::Disabled)?;
    let names = &settings.names;
    Ok(BusPorts {
        commands: TopicSubscriber::open(&node, names.wheel_cmd())?,
        states: TopicPublisher::open(&node, names.wheel_state())?,
        health: TopicPublisher::open(&node, names.health(ProcessKind::MotorBridge))?,
        node,
    })
}

/// The configured driver on the serial port (`None` while the port is closed).
type SerialDriver = Box<dyn MotorDevice<Option<SerialTransport>>>;

/// Runs the bridge until a stop is requested or the bus fails; returns the exit code.
pub fn run(settings: &Settings, shutdown: &Shutdown) -> Exit {
    let bus = match open_bus(settings) {
        Ok(b) => b,
        Err(e) => {
            error!("cannot open the bus under prefix '{}': {e:#}", settings.names.prefix());
            return Exit::Bus;
        }
    };
    publish_health(&bus, Status { state: HealthState::Starting, fault: 0 }, [0; 8]);
    let port = settings.port.display().to_string();
    let transport = match SerialTransport::open(&settings.port, settings.baud) {
        Ok(t) => t,
        Err(e) => {
            error!("cannot open serial port {port}: {e}");
            return Exit::Device;
        }
    };
    let link = Link::new(Some(transport), Duration::from_nanos(settings.reply_timeout_ns));
    let mut driver = driver(settings.mode, link, settings.limits);
    if let Err(e) = connect_at_startup(&mut driver, shutdown) {
        error!("{} on serial port {port} failed its device check: {e}", settings.mode.name());
        return Exit::Device;
    }
    info!(
        "{} on {port} ready: period {} ms, command timeout {} ms",
        settings.mode.name(),
        settings.period_ns / 1_000_000,
        settings.cmd_timeout_ns / 1_000_000
    );
    if !lightseek_runtime::rt::tight_timer_slack() {
        warn!("the kernel refused a tight timer slack: wake-ups may be up to 50 us late");
    }
    let mut systemd = Systemd::from_env();
    systemd.ready();
    let mut bridge = Loop::new(settings, driver);
    let exit = bridge.serve(&bus, shutdown, &mut systemd);
    systemd.stopping();
    let torque_off = bridge.stop_device();
    bridge.publish_final(&bus, torque_off);
    publish_health(&bus, Status { state: HealthState::Stopping, fault: 0 }, bridge.counters());
    exit
}

fn connect_at_startup(driver: &mut SerialDriver, shutdown: &Shutdown) -> Result<(), ConnectError> {
    let mut attempt = 1;
    loop {
        match driver.connect(false) {
            Ok(()) => return Ok(()),
            Err(e @ ConnectError::WrongModel { .. }) => return Err(e),
            Err(e) if attempt >= CONNECT_ATTEMPTS || shutdown.requested() => return Err(e),
            Err(e) => debug!("device check attempt {attempt} failed: {e}"),
        }
        attempt += 1;
        sleep_until_ns(monotonic_ns() + CONNECT_RETRY_NS);
    }
}

/// Polls the command subscriber's shared memory until a sample is there (true) or `until_ns`.
fn spin_for_command(bus: &BusPorts, until_ns: u64) -> bool {
    while monotonic_ns() < until_ns {
        // An error here is the receive's to report, on the next take_commands.
        if bus.commands.subscriber().has_samples().unwrap_or(true) {
            return true;
        }
        std::hint::spin_loop();
    }
    false
}

/// Best effort: used at startup and exit, where a bus failure changes nothing.
fn publish_health(bus: &BusPorts, status: Status, counters: [u64; 8]) {
    if let Err(e) = bus.health.send(health::record(status, counters, monotonic_ns())) {
        error!("cannot publish health: {e}");
    }
}

/// What one [`Loop::take_commands`] found.
#[derive(Debug, Clone, Copy, Default)]
struct Taken {
    /// Something new to write: a new command, or the publisher left.
    fresh: bool,
    /// A command with a new `seq` arrived: its publish stamp.
    new_command: Option<u64>,
}

/// Whether the port is open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Connection {
    Up,
    /// Closed; next reopen attempt at `retry_ns`, then wait `backoff_ns` more.
    Down {
        retry_ns: u64,
        backoff_ns: u64,
        attempts: u32,
    },
}

/// Loop state across cycles.
struct Loop<'s> {
    settings: &'s Settings,
    driver: SerialDriver,
    watchdog: CommandWatchdog,
    connection: Connection,
    counters: BridgeCounters,
    failed_cycles: u32,
    device_fault: Option<u32>,
    readback: Readback,
    t_cmd_written_ns: u64,
    cmd_seq_applied: u64,
    last_counted_seq: u64,
    rejected_streak: bool,
    status: Option<Status>,
    next_health_ns: u64,
}

impl<'s> Loop<'s> {
    fn new(settings: &'s Settings, driver: SerialDriver) -> Self {
        Self {
            settings,
            driver,
            watchdog: CommandWatchdog::new(settings.cmd_timeout_ns, settings.mode, settings.limits),
            connection: Connection::Up,
            counters: BridgeCounters::default(),
            failed_cycles: 0,
            device_fault: None,
            readback: Readback::default(),
            t_cmd_written_ns: 0,
            cmd_seq_applied: 0,
            last_counted_seq: 0,
            rejected_streak: false,
            status: None,
            next_health_ns: 0,
        }
    }

    fn counters(&self) -> [u64; 8] {
        health::counters(&self.counters, &self.driver.stats())
    }

    /// Runs a device cycle as soon as a new command arrives, so its bytes go out within
    /// microseconds of the daemon's publish (with at least [`MIN_CYCLE_NS`] between cycles), and
    /// at least once per `period_ns` without commands, for the watchdog, the heartbeat and
    /// the readback.
    fn serve(&mut self, bus: &BusPorts, shutdown: &Shutdown, systemd: &mut Systemd) -> Exit {
        let period_ns = self.settings.period_ns;
        let mut next_cycle_ns = monotonic_ns();
        let mut last_cycle_ns: Option<u64> = None;
        let mut pending = false;
        // Events the last wait drained, applied after the next receive.
        let mut waited = lightseek_bus::EventSummary::default();
        // The daemon's rhythm: once its command is overdue, ask iceoryx2 whether it died.
        let mut daemon = ProducerWatch::new(OVERDUE_SLACK_NS);
        let mut spin_lead = SpinLead::default();
        let mut grid = CommandGrid::default();
        let mut spins = (0_u64, 0_u64);
        loop {
            if shutdown.requested() {
                info!(
                    polls = spins.0,
                    caught = spins.1,
                    lead_us = spin_lead.lead_ns() / 1000,
                    "stop requested (polls for a command, and those it arrived during)"
                );
                return Exit::Ok;
            }
            let now_ns = monotonic_ns();
            match self.take_commands(bus, now_ns, std::mem::take(&mut waited)) {
                Ok(Taken { fresh, new_command }) => {
                    pending |= fresh;
                    if let Some(t_ns) = new_command {
                        // The daemon's publish stamp: its rhythm without our wake-up's jitter.
                        let published_ns = t_ns.min(now_ns);
                        daemon.arrived(published_ns);
                        grid.published(published_ns, daemon.interval_ns());
                    }
                }
                Err(e) => {
                    error!("command subscription failed, stopping: {e}");
                    return Exit::Bus;
                }
            }
            if !pending
                && let Some(dead) = daemon.scan_if_due(&bus.node, now_ns)
                && dead > 0
            {
                // The scan sent the dead publisher's event to our listener: take it now.
                debug!("dead-node scan cleaned up {dead} node(s)");
                continue;
            }
            let earliest_ns = last_cycle_ns.map_or(0, |t| t.saturating_add(MIN_CYCLE_NS));
            if (pending && now_ns >= earliest_ns) || now_ns >= next_cycle_ns {
                pending = false;
                next_cycle_ns = now_ns.saturating_add(period_ns);
                let decision = self.decide(now_ns);
                let healthy = match self.connection {
                    Connection::Up => self.cycle(&decision, now_ns),
                    Connection::Down { .. } => {
                        self.try_reconnect(now_ns);
                        false
                    }
                };
                // The gap counts from the end of the cycle: the serial line gets a rest
                // however long the transactions took.
                last_cycle_ns = Some(monotonic_ns());
                if let Err(e) = self.publish(bus, &decision, healthy) {
                    error!("cannot publish, stopping: {e}");
                    return Exit::Bus;
                }
                if healthy {
                    systemd.keep_alive();
                }
                continue;
            }
            if pending {
                // A command came in too soon after the last cycle: hold it until allowed.
                sleep_until_ns(earliest_ns.min(next_cycle_ns));
                continue;
            }
            // The daemon's next command is due at `due`: be awake just before, then poll.
            let rhythmic = daemon.interval_ns().is_some_and(|i| i >= MIN_SPIN_INTERVAL_NS);
            let due = grid.due_ns().filter(|_| self.settings.spin && rhythmic);
            let lead_ns = spin_lead.lead_ns();
            if let Some(due) = due
                && now_ns + lead_ns >= due
                && now_ns <= due + SPIN_AFTER_NS
            {
                spins.0 += 1;
                spins.1 += u64::from(spin_for_command(bus, due + SPIN_AFTER_NS));
                continue;
            }
            let mut until_ns = daemon.scan_at_ns().map_or(next_cycle_ns, |t| t.min(next_cycle_ns));
            if let Some(due) = due.filter(|d| d.saturating_sub(lead_ns) > now_ns) {
                until_ns = until_ns.min(due - lead_ns);
            }
            let wait = Duration::from_nanos(until_ns.saturating_sub(now_ns).min(MAX_WAIT_NS));
            match bus.commands.wait_events(wait) {
                Ok(events) => {
                    if events == lightseek_bus::EventSummary::default() {
                        // Timed out: how late this machine wakes us sets the next lead.
                        spin_lead.woke(now_ns + wait.as_nanos() as u64, monotonic_ns());
                    }
                    waited = events;
                }
                Err(e) => {
                    error!("command subscription failed, stopping: {e}");
                    return Exit::Bus;
                }
            }
        }
    }

    /// Takes the newest command, then the events (`waited`: those a wait already drained).
    fn take_commands(
        &mut self,
        bus: &BusPorts,
        now_ns: u64,
        waited: lightseek_bus::EventSummary,
    ) -> Result<Taken, lightseek_bus::ReceiveError> {
        // Events first, so a command published after this drain still wakes the next wait;
        // then receive, then honour a departure, so a last command sent just before the
        // publisher left does not keep the wheels turning.
        let events = bus.commands.take_events()?;
        let mut taken = Taken::default();
        if let Some(latest) = bus.commands.receive_latest()? {
            taken.fresh = self.watchdog.receive(latest.value, now_ns);
            taken.new_command = taken.fresh.then_some(latest.value.t_ns).filter(|t| *t != 0);
        }
        if waited.publisher_gone() || events.publisher_gone() {
            if !self.watchdog.is_gone() {
                info!("command publisher gone (stopped or found dead): zeroing the wheels now");
            }
            self.watchdog.publisher_gone();
            taken.fresh = true;
        }
        Ok(taken)
    }

    fn decide(&mut self, now_ns: u64) -> Decision {
        let d = self.watchdog.decide(now_ns);
        if d.became_stale {
            self.counters.watchdog_zeroings += 1;
            if let Some(reason) = d.stale {
                warn!("command watchdog: zeroing the wheels ({})", reason.describe());
            }
        }
        if d.became_fresh {
            info!("receiving fresh commands (seq {})", d.seq);
        }
        if d.rejected && d.is_new {
            self.counters.commands_rejected += 1;
            if !self.rejected_streak {
                warn!("command seq {} has a non-finite wheel speed; sending zero", d.seq);
            }
        }
        self.rejected_streak = d.rejected;
        d
    }

    /// One device cycle; true if every transaction succeeded.
    fn cycle(&mut self, decision: &Decision, now_ns: u64) -> bool {
        let mut first_error: Option<LinkError> = None;
        let write = self.driver.write_command(&decision.drive);
        // The command is each driver's last instruction sent in write_command.
        let written_ns = self.driver.link().last_write_ns();
        let device_absent = matches!(write, Err(LinkError::Timeout { .. } | LinkError::Io(_)));
        match write {
            Ok(()) => {
                // A re-send of the same command keeps its first write time: that is when the
                // command reached the wheels.
                if decision.seq != self.cmd_seq_applied || self.t_cmd_written_ns == 0 {
                    self.t_cmd_written_ns = written_ns;
                    self.cmd_seq_applied = decision.seq;
                }
                if decision.seq != 0 && decision.seq != self.last_counted_seq {
                    self.counters.commands_applied += 1;
                    self.last_counted_seq = decision.seq;
                }
            }
            Err(e) => first_error = Some(e),
        }
        if !device_absent {
            if let Err(e) = self.driver.service(now_ns, self.failed_cycles > 0) {
                first_error.get_or_insert(e);
            }
            match self.driver.read_state() {
                Ok(r) => self.readback = r,
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match first_error {
            None => {
                if self.failed_cycles > 0 {
                    info!("device answering again after {} failed cycles", self.failed_cycles);
                }
                self.failed_cycles = 0;
                self.device_fault = None;
                true
            }
            Some(e) => {
                self.failed_cycles = self.failed_cycles.saturating_add(1);
                self.device_fault = Some(health::fault_of(&e));
                if self.failed_cycles == 1 {
                    warn!("device transaction failed: {e}");
                } else {
                    debug!("device transaction failed ({} in a row): {e}", self.failed_cycles);
                }
                // A hung-up port (unplugged) will not come back by itself: reopen at once.
                if self.failed_cycles >= self.settings.reconnect_after_failed_cycles || e.is_disconnect() {
                    warn!(
                        "closing {} ({e}, {} failed cycles in a row); reopening with backoff",
                        self.settings.port.display(),
                        self.failed_cycles
                    );
                    self.driver.link_mut().replace_transport(None);
                    self.connection = Connection::Down { retry_ns: now_ns, backoff_ns: BACKOFF_START_NS, attempts: 0 };
                }
                false
            }
        }
    }

    fn try_reconnect(&mut self, now_ns: u64) {
        let Connection::Down { retry_ns, backoff_ns, attempts } = self.connection else { return };
        if now_ns < retry_ns {
            return;
        }
        let port = self.settings.port.display().to_string();
        let result = SerialTransport::open(&self.settings.port, self.settings.baud)
            .map_err(|e| format!("cannot open {port}: {e}"))
            .and_then(|t| {
                self.driver.link_mut().replace_transport(Some(t));
                self.driver.connect(true).map_err(|e| format!("{port}: {e}"))
            });
        match result {
            Ok(()) => {
                info!("reconnected to {port}");
                self.counters.reconnects += 1;
                self.connection = Connection::Up;
                self.failed_cycles = 0;
                self.device_fault = None;
            }
            Err(e) => {
                if attempts == 0 {
                    warn!("reconnect failed, retrying with backoff: {e}");
                } else {
                    debug!("reconnect attempt {} failed: {e}", attempts + 1);
                }
                self.driver.link_mut().replace_transport(None);
                self.connection = Connection::Down {
                    retry_ns: now_ns.saturating_add(backoff_ns),
                    backoff_ns: (backoff_ns * 2).min(BACKOFF_MAX_NS),
                    attempts: attempts.saturating_add(1),
                };
            }
        }
    }

    fn publish(&mut self, bus: &BusPorts, decision: &Decision, healthy: bool) -> Result<(), lightseek_bus::SendError> {
        let now_ns = monotonic_ns();
        let mut flags = WheelStateFlags::NONE;
        flags.set(WheelStateFlags::WATCHDOG_ZEROED, decision.stale.is_some());
        flags.set(WheelStateFlags::DEVICE_ERROR, !healthy);
        bus.states.send(self.state(now_ns, flags))?;
        self.counters.states_published += 1;
        let down = matches!(self.connection, Connection::Down { .. });
        let status = Status::of(down, self.device_fault, decision.stale.is_some());
        if self.status != Some(status) || now_ns >= self.next_health_ns {
            bus.health.send(health::record(status, self.counters(), now_ns))?;
            self.status = Some(status);
            self.next_health_ns = now_ns.saturating_add(HEALTH_PERIOD_NS);
        }
        Ok(())
    }

    /// Zero, then torque off, if the port is open; true if the device took both.
    fn stop_device(&mut self) -> bool {
        if matches!(self.connection, Connection::Down { .. }) {
            warn!("port closed at shutdown; cannot send the final zero and torque off");
            return false;
        }
        match self.driver.stop() {
            Ok(()) => {
                info!("wheels zeroed and torque off");
                true
            }
            Err(e) => {
                warn!("final zero / torque off failed: {e}");
                false
            }
        }
    }

    /// The last WheelState, after [`Self::stop_device`]: TORQUE_OFF if the device took it.
    fn publish_final(&self, bus: &BusPorts, torque_off: bool) {
        let mut flags = WheelStateFlags::NONE;
        flags.set(WheelStateFlags::TORQUE_OFF, torque_off);
        flags.set(WheelStateFlags::DEVICE_ERROR, !torque_off);
        if let Err(e) = bus.states.send(self.state(monotonic_ns(), flags)) {
            warn!("cannot publish the final wheel state: {e}");
        }
    }

    /// The last readback and applied command as a WheelState.
    fn state(&self, t_ns: u64, flags: WheelStateFlags) -> WheelState {
        WheelState {
            t_ns,
            left_ticks: self.readback.left_ticks,
            right_ticks: self.readback.right_ticks,
            left_radps: self.readback.left_radps,
            right_radps: self.readback.right_radps,
            flags,
            t_cmd_written_ns: self.t_cmd_written_ns,
            cmd_seq_applied: self.cmd_seq_applied,
            ..WheelState::zeroed()
        }
    }
}
