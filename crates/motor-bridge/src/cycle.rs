//! The device side of the bridge loop, for [`crate::node`]: the newest command through the
//! watchdog, one device cycle (write, upkeep, readback), closing and reopening the port with
//! backoff, WheelState and Health out, and the final zero + torque off. It decides nothing
//! about when: every method gets the time from the node.

use lightseek_bus::payload::BATTERY_PERIOD_NS;
use lightseek_bus::{Battery, HealthState, WheelState, WheelStateFlags};
use lightseek_device::{Backoff, Readback, WheelDrive};
use lightseek_tb3::MotorKind;
use tracing::{debug, info, warn};

use crate::command::{CommandWatchdog, Decision};
use crate::config::Settings;
use crate::driver::{Driver, driver};
use crate::health::{self, BridgeCounters, Status};
use crate::link::{Link, LinkError, LinkStats};
use crate::ports::BridgePorts;
use crate::transport::Transport;

/// Health records go out at least this often.
pub const HEALTH_PERIOD_NS: u64 = 1_000_000_000;
/// Reopen backoff: first wait.
pub const BACKOFF_START_NS: u64 = 100_000_000;
/// Reopen backoff: cap.
pub const BACKOFF_MAX_NS: u64 = 2_000_000_000;

/// The battery's own counters, apart from the wheel link's health (the battery is optional:
/// none of these fails a cycle or stops the bridge). Its transactions still count in the
/// link's statistics (`timeouts`, `crc_errors`, ...), as every transaction on the line does.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct BatteryCounters {
    /// Readings published.
    pub published: u64,
    /// Reads that failed (timeout, CRC, ...).
    pub read_errors: u64,
    /// Readings the bus would not take.
    pub publish_errors: u64,
    /// Readings whose charge was outside 0..100 (the firmware does not clamp) and was clamped.
    pub charge_clamped: u64,
}

/// What one [`DeviceCycle::take_commands`] found.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Taken {
    /// Something new to write: a new command, or the publisher left.
    pub fresh: bool,
    /// A command with a new `seq` arrived: its publish stamp.
    pub new_command: Option<u64>,
    /// A command was waiting (new or not).
    pub received: bool,
    /// No event was waiting (a timed wait before this ran out).
    pub no_events: bool,
}

/// Whether the port is open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Connection {
    /// Open and set up.
    Up,
    /// Closed; reopened when the cycle's [`Backoff`] says.
    Down {
        /// Failed attempts so far.
        attempts: u32,
    },
}

/// Loop state across cycles.
pub(crate) struct DeviceCycle<T: Transport> {
    mode: MotorKind,
    port: String,
    reconnect_after_failed_cycles: u32,
    /// The configured driver on a transport that is `None` while the port is closed.
    driver: Driver<Option<T>>,
    watchdog: CommandWatchdog,
    connection: Connection,
    /// When to reopen a closed port: at once after the close, then 100 ms, 200 ms, ... 2 s
    /// after each failed attempt.
    reopen: Backoff,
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
    next_battery_ns: u64,
    battery_wanted: bool,
    battery_counters: BatteryCounters,
}

impl<T: Transport> DeviceCycle<T> {
    /// The configured driver with its port still closed.
    pub(crate) fn new(settings: &Settings) -> Self {
        let link = Link::new(None, std::time::Duration::from_nanos(settings.reply_timeout_ns));
        Self {
            mode: settings.mode,
            port: settings.port.display().to_string(),
            reconnect_after_failed_cycles: settings.reconnect_after_failed_cycles,
            driver: driver(settings.mode, link, settings.limits),
            watchdog: CommandWatchdog::new(settings.cmd_timeout_ns, settings.mode, settings.limits),
            connection: Connection::Up,
            reopen: Backoff::new(BACKOFF_START_NS, BACKOFF_MAX_NS),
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
            next_battery_ns: 0,
            battery_wanted: false,
            battery_counters: BatteryCounters::default(),
        }
    }

    /// The port as configured, for the log.
    pub(crate) fn port(&self) -> &str {
        &self.port
    }

    /// The driver, to connect it or hand it a transport.
    pub(crate) fn driver_mut(&mut self) -> &mut Driver<Option<T>> {
        &mut self.driver
    }

    /// Whether the port is open.
    pub(crate) fn connection(&self) -> Connection {
        self.connection
    }

    /// The eight Health counters.
    pub(crate) fn counters(&self) -> [u64; 8] {
        health::counters(&self.counters, &self.link_stats())
    }

    fn link_stats(&self) -> LinkStats {
        self.driver.link().stats()
    }

    /// Takes the events, then the newest command.
    ///
    /// # Errors
    /// The command subscription failed.
    pub(crate) fn take_commands<P: BridgePorts>(&mut self, ports: &mut P, now_ns: u64) -> Result<Taken, P::Error> {
        // Events first, so a command published after this drain still wakes the next wait;
        // then receive, then honour a departure, so a last command sent just before the
        // publisher left does not keep the wheels turning.
        let events = ports.take_command_events()?;
        let mut taken = Taken { no_events: events.is_empty(), ..Taken::default() };
        if let Some(latest) = ports.receive_latest_command()? {
            taken.received = true;
            taken.fresh = self.watchdog.receive(latest, now_ns);
            taken.new_command = taken.fresh.then_some(latest.t_ns).filter(|t| *t != 0);
        }
        if events.publisher_gone() {
            if !self.watchdog.is_gone() {
                info!("command publisher gone (stopped or found dead): zeroing the wheels now");
            }
            self.watchdog.publisher_gone();
            taken.fresh = true;
        }
        Ok(taken)
    }

    /// The command for the cycle at `now_ns`, with its transitions logged and counted.
    pub(crate) fn decide(&mut self, now_ns: u64) -> Decision {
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

    /// One device cycle at `now_ns`; true if every transaction succeeded. Enough failures
    /// in a row (or a hung-up port) close the port: [`Connection::Down`], first retry at once.
    pub(crate) fn cycle(&mut self, decision: &Decision, now_ns: u64) -> bool {
        let mut first_error: Option<LinkError> = None;
        let write = self.driver.write_command(&decision.drive);
        let device_absent = matches!(write, Err(LinkError::Timeout { .. } | LinkError::Io(_)));
        match write {
            Ok(written_ns) => {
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
                if self.failed_cycles >= self.reconnect_after_failed_cycles || e.is_disconnect() {
                    warn!(
                        "closing {} ({e}, {} failed cycles in a row); reopening with backoff",
                        self.port, self.failed_cycles
                    );
                    self.driver.link_mut().replace_transport(None);
                    self.connection = Connection::Down { attempts: 0 };
                    // A hung-up or dead port is retried at once, then with backoff.
                    self.reopen.reset();
                }
                false
            }
        }
    }

    /// Reopens and sets up the device if the backoff allows it at `now_ns`; on failure the
    /// next attempt waits twice as long as this one did (100 ms, 200 ms, ... 2 s).
    pub(crate) fn try_reconnect<P: BridgePorts<Transport = T>>(&mut self, now_ns: u64, ports: &mut P) {
        let Connection::Down { attempts } = self.connection else { return };
        if !self.reopen.is_due(now_ns) {
            return;
        }
        let port = &self.port;
        let driver = &mut self.driver;
        let result = ports.open_transport().map_err(|e| format!("cannot open {port}: {e}")).and_then(|t| {
            driver.link_mut().replace_transport(Some(t));
            driver.connect(true).map_err(|e| format!("{port}: {e}"))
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
                self.reopen.failed(now_ns);
                self.connection = Connection::Down { attempts: attempts.saturating_add(1) };
            }
        }
    }

    /// The cycle's WheelState, and Health when the status changed or one is due; both
    /// stamped with the host's clock now ([`BridgePorts::now_ns`]).
    ///
    /// # Errors
    /// Publishing failed.
    pub(crate) fn publish<P: BridgePorts>(
        &mut self,
        ports: &mut P,
        decision: &Decision,
        healthy: bool,
    ) -> Result<(), P::Error> {
        let now_ns = ports.now_ns();
        let mut flags = WheelStateFlags::NONE;
        flags.set(WheelStateFlags::WATCHDOG_ZEROED, decision.stale.is_some());
        flags.set(WheelStateFlags::DEVICE_ERROR, !healthy);
        ports.send_state(self.state(now_ns, flags))?;
        self.counters.states_published += 1;
        // Read by [`Self::battery`]: a host with no battery topic never costs the link a read.
        self.battery_wanted = ports.battery_wanted();
        let down = matches!(self.connection, Connection::Down { .. });
        let status = Status::of(down, self.device_fault, decision.stale.is_some());
        if self.status != Some(status) || now_ns >= self.next_health_ns {
            ports.send_health(health::record(status, self.counters(), now_ns))?;
            self.status = Some(status);
            self.next_health_ns = now_ns.saturating_add(HEALTH_PERIOD_NS);
        }
        Ok(())
    }

    /// After a healthy cycle's [`Self::publish`], once a [`BATTERY_PERIOD_NS`]: reads the
    /// battery and publishes it, its charge clamped to 0..100. After the wheel state went out,
    /// so a slow or failed read (up to the reply timeout) never delays a wheel command or its
    /// state; a failed read or publish is counted ([`Self::battery_counters`]) and logged
    /// (the first and every 100th), and fails nothing else: it is retried a period later. True
    /// when it used the line (the node restarts the line's rest after it).
    pub(crate) fn battery<P: BridgePorts>(&mut self, ports: &mut P, healthy: bool, now_ns: u64) -> bool {
        if !(self.battery_wanted && healthy && now_ns >= self.next_battery_ns) {
            return false;
        }
        if !matches!(self.connection, Connection::Up) {
            return false;
        }
        self.next_battery_ns = now_ns.saturating_add(BATTERY_PERIOD_NS);
        let c = &mut self.battery_counters;
        let reading = match self.driver.read_battery() {
            None => return false,
            Some(Ok(b)) => b,
            Some(Err(e)) => {
                c.read_errors += 1;
                if c.read_errors == 1 || c.read_errors.is_multiple_of(100) {
                    warn!(count = c.read_errors, "battery read failed (the wheels are unaffected): {e}");
                }
                return true;
            }
        };
        let charge_percent = reading.charge_percent.clamp(0.0, 100.0);
        if charge_percent != reading.charge_percent {
            c.charge_clamped += 1;
        }
        let battery =
            Battery { t_ns: ports.now_ns(), voltage_v: reading.voltage_v, charge_percent, ..Battery::zeroed() };
        let c = &mut self.battery_counters;
        match ports.send_battery(battery) {
            Ok(()) => c.published += 1,
            Err(e) => {
                c.publish_errors += 1;
                if c.publish_errors == 1 || c.publish_errors.is_multiple_of(100) {
                    warn!(count = c.publish_errors, "cannot publish the battery (the bridge goes on): {e}");
                }
            }
        }
        true
    }

    /// The battery's counters.
    pub(crate) fn battery_counters(&self) -> BatteryCounters {
        self.battery_counters
    }

    /// Best effort (startup and exit, where a bus failure changes nothing): a Health record
    /// in `state`, stamped with the host's clock.
    pub(crate) fn publish_health<P: BridgePorts>(&self, ports: &mut P, state: HealthState) {
        let now_ns = ports.now_ns();
        if let Err(e) = ports.send_health(health::record(Status { state, fault: 0 }, self.counters(), now_ns)) {
            tracing::error!("cannot publish health: {e}");
        }
    }

    /// Zero, then torque off, if the port is open; true if the device took both.
    pub(crate) fn stop_device(&mut self) -> bool {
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
    pub(crate) fn publish_final<P: BridgePorts>(&self, ports: &mut P, torque_off: bool) {
        let mut flags = WheelStateFlags::NONE;
        flags.set(WheelStateFlags::TORQUE_OFF, torque_off);
        flags.set(WheelStateFlags::DEVICE_ERROR, !torque_off);
        let now_ns = ports.now_ns();
        if let Err(e) = ports.send_state(self.state(now_ns, flags)) {
            warn!("cannot publish the final wheel state: {e}");
        }
    }

    /// The motor path, for the log.
    pub(crate) fn mode(&self) -> MotorKind {
        self.mode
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
