//! The bridge's loop. One thread, woken only when something is due: at each publishing
//! tick (`publish.rate_hz`, 20 Hz, and the bus drain at least every [`MAX_BATCH_NS`]), at
//! each status tick (1 Hz), when DDS delivers (`/cmd_vel`, a service call: their readers are
//! registered with one mio poll, edge-triggered), at a waiting call's timeout, and, while a
//! call waits for the daemon, on the daemon's mode records. Each pass drains the bus (wheel
//! states into the odometry, every light sample since the last pass out as `/illuminance`,
//! the newest telemetry, battery and mode), takes what DDS delivered (`/cmd_vel` through the
//! gate to `manual_cmd`, service calls to `mode_request`), answers the calls the daemon has
//! answered or that timed out, and publishes odometry and status when due.
//!
//! Why batched: each DDS write wakes RustDDS's event loop and, on a reliable topic, brings
//! back the reader's ACKNACK (another wake-up), so the bridge's CPU is mostly wake-ups
//! (docs/ros2.md, "Cost"). The light samples of one tick (2 or 3 at 50 Hz) go out with the
//! odometry in one burst instead of one wake-up each; a `/cmd_vel` is still taken as it
//! arrives.

use std::io::ErrorKind;
use std::os::fd::AsRawFd;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use lightseek_bus::payload::{ModeAction, ModeState};
use lightseek_bus::{Battery, EscTelemetry, LightSample, Topic};
use lightseek_ros2::battery::battery_state;
use lightseek_ros2::config::Valid;
use lightseek_ros2::gate::{CmdVelGate, CmdVelMsg, GateCounters, Verdict};
use lightseek_ros2::odom::OdomTracker;
use lightseek_ros2::stamp::ClockOffset;
use lightseek_ros2::state::{StateInputs, diagnostics};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_runtime::{Exit, Shutdown, Systemd, sleep_until_ns};
use lightseek_tb3::DiffDriveGeometry;
use ros2_client::RmwRequestId;
use ros2_client::dds::rustdds::mio1::unix::SourceFd;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use tracing::{info, warn};

use crate::bus::BusPorts;
use crate::dds::{CMD_VEL_TOKEN, DdsPorts, Received, SERVICE_TOKEN_BASE, SERVICES};
use crate::requests::{Requests, Submitted};

/// Longest a bus sample waits for the loop: light samples go out as `/illuminance` at most
/// this late (at the default 20 Hz, the odometry tick itself).
pub const MAX_BATCH_NS: u64 = 50_000_000;
/// Passes for DDS input (`/cmd_vel`, a call) are at least this far apart, so a flood costs at
/// most 100 passes a second (a teleop at 10 Hz is taken at once); the gate takes 50 messages
/// a second (burst 5) and DDS keeps the last 10 meanwhile.
pub const MIN_INPUT_GAP_NS: u64 = 10_000_000;
/// The poll token of the mode topic's listener (registered while a service call waits).
const MODE_TOKEN: Token = Token(SERVICE_TOKEN_BASE + SERVICES.len());

/// The bus drain period: [`MAX_BATCH_NS`] at most, and a whole fraction of the odometry
/// period, so the two ticks coincide and cost one wake-up (20 Hz: both 50 ms).
pub fn drain_period_ns(odom_period_ns: u64) -> u64 {
    let per_odom = odom_period_ns.div_ceil(MAX_BATCH_NS).max(1);
    odom_period_ns / per_odom
}

/// What the poll reported since the last pass: the inputs to take.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Woken {
    cmd_vel: bool,
    calls: [bool; SERVICES.len()],
    mode: bool,
}

impl Woken {
    /// DDS input woke this pass.
    fn dds(&self) -> bool {
        self.cmd_vel || self.calls.iter().any(|c| *c)
    }

    /// Everything: the first pass, and the status tick's check that no edge was missed.
    const ALL: Woken = Woken { cmd_vel: true, calls: [true; SERVICES.len()], mode: true };

    fn mark(&mut self, token: Token) {
        match token {
            CMD_VEL_TOKEN => self.cmd_vel = true,
            MODE_TOKEN => self.mode = true,
            Token(t) => {
                if let Some(c) = t.checked_sub(SERVICE_TOKEN_BASE).and_then(|i| self.calls.get_mut(i)) {
                    *c = true;
                }
            }
        }
    }
}

/// Odometry is not published from a wheel state older than this (the motor bridge is gone).
pub const WHEEL_STALE_NS: u64 = 1_000_000_000;

/// A battery reading older than this (the motor bridge reads once a second) is not published.
pub const BATTERY_STALE_NS: u64 = 5_000_000_000;

/// What the bridge counted since it started (logged at exit, published on `/diagnostics`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// `/odom` records published.
    pub odom_published: u64,
    /// `/illuminance` records published.
    pub illuminance_published: u64,
    /// DDS writes that failed.
    pub dds_write_errors: u64,
    /// Bus receives or sends that failed.
    pub bus_errors: u64,
    /// `/cmd_vel` messages or calls that did not decode.
    pub bad_messages: u64,
    /// Manual commands sent to the daemon.
    pub manual_sent: u64,
}

fn clock_offset() -> ClockOffset {
    let mono = monotonic_ns();
    let wall = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64);
    ClockOffset::new(mono, wall)
}

/// Runs until shutdown; returns the exit code (errors are logged here).
pub fn run(v: &Valid, shutdown: &Shutdown, systemd: &mut Systemd) -> Exit {
    let bus = match BusPorts::open(&v.bus, v.cmd_vel.is_some(), v.services_timeout_ns.is_some()) {
        Ok(b) => b,
        Err(e) => {
            tracing::error!("bus: {e}");
            return Exit::Bus;
        }
    };
    let mut dds = match DdsPorts::open(v) {
        Ok(d) => d,
        Err(e) => {
            tracing::error!("{e}");
            return Exit::Fault;
        }
    };
    let mut poll = match Poll::new().and_then(|p| dds.register(p.registry()).map(|()| p)) {
        Ok(p) => p,
        Err(e) => {
            tracing::error!("DDS: cannot poll its readers: {e}");
            return Exit::Fault;
        }
    };
    info!(
        domain_id = v.domain_id,
        namespace = %v.names.ros_namespace(),
        cmd_vel = v.cmd_vel.is_some(),
        services = dds.service_count() > 0,
        "ROS 2 bridge up: {} on DDS, bus prefix {}",
        v.names.dds_topic("odom"),
        v.bus.prefix()
    );
    systemd.ready();
    let mut events = Events::with_capacity(16);
    let mut lp = Loop::new(v);
    let mut woken = Woken::ALL;
    let mut mode_polled = false;
    let mut last_input_ns = 0_u64;
    while !shutdown.requested() {
        let now = monotonic_ns();
        lp.pass(v, &bus, &dds, now, woken);
        if woken.dds() {
            last_input_ns = now;
        }
        systemd.keep_alive();
        // A waiting call is answered on the daemon's record as it arrives, not at the next
        // tick; with none waiting the mode records (10 Hz) do not wake the loop.
        let waiting = lp.requests.as_ref().is_some_and(|r| r.next_deadline_ns().is_some());
        if waiting != mode_polled {
            let fd = bus.mode_fd().as_raw_fd();
            let mut source = SourceFd(&fd);
            let done = if waiting {
                poll.registry().register(&mut source, MODE_TOKEN, Interest::READABLE)
            } else {
                poll.registry().deregister(&mut source)
            };
            match done {
                Ok(()) => mode_polled = waiting,
                Err(e) => {
                    warn!("poll: cannot (de)register the mode topic: {e}");
                    lp.counters.bus_errors += 1;
                }
            }
        }
        let timeout = Duration::from_nanos(lp.next_wake(now).saturating_sub(monotonic_ns()));
        woken = Woken::default();
        match poll.poll(&mut events, Some(timeout)) {
            Ok(()) => events.iter().for_each(|e| woken.mark(e.token())),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => {
                tracing::error!("poll: {e}");
                lp.stop(&bus);
                return Exit::Fault;
            }
        }
        woken.mode |= mode_polled;
        // A flood from the network is read at most every MIN_INPUT_GAP_NS (as the old 10 ms
        // poll did), not once per message: what arrives meanwhile waits in DDS's history.
        if woken.dds() {
            let gap_end = last_input_ns.saturating_add(MIN_INPUT_GAP_NS);
            if gap_end > monotonic_ns() {
                sleep_until_ns(gap_end);
            }
        }
    }
    lp.stop(&bus);
    info!(?lp.counters, gate = ?lp.gate.as_ref().map(CmdVelGate::counters), requests = ?lp.requests.as_ref().map(Requests::counters), "stopped");
    Exit::Ok
}

/// The loop's state between passes.
struct Loop {
    odom: OdomTracker,
    /// The light samples of this pass, published with its other writes.
    light: Vec<LightSample>,
    telemetry: Option<EscTelemetry>,
    mode: Option<ModeState>,
    battery: Option<Battery>,
    gate: Option<CmdVelGate>,
    requests: Option<Requests<(usize, RmwRequestId)>>,
    offset: ClockOffset,
    next_odom_ns: u64,
    next_drain_ns: u64,
    drain_period_ns: u64,
    next_status_ns: u64,
    last_manual_ns: Option<u64>,
    counters: Counters,
}

impl Loop {
    fn new(v: &Valid) -> Loop {
        let now = monotonic_ns();
        Loop {
            odom: OdomTracker::new(DiffDriveGeometry::TB3_BURGER),
            light: Vec::with_capacity(LightSample::QOS.data.subscriber_buffer_size),
            telemetry: None,
            mode: None,
            battery: None,
            gate: v.cmd_vel.map(|(rules, _)| CmdVelGate::new(rules)),
            requests: v.services_timeout_ns.map(|t| Requests::new(u64::from(std::process::id()) << 32, t)),
            offset: clock_offset(),
            next_odom_ns: now,
            next_drain_ns: now,
            drain_period_ns: drain_period_ns(v.odom_period_ns),
            next_status_ns: now,
            last_manual_ns: None,
            counters: Counters::default(),
        }
    }

    /// The next tick, or a waiting call's timeout, whichever is first.
    fn next_wake(&self, now: u64) -> u64 {
        let call = self.requests.as_ref().and_then(Requests::next_deadline_ns).unwrap_or(u64::MAX);
        self.next_odom_ns.min(self.next_drain_ns).min(self.next_status_ns).min(call).max(now)
    }

    fn pass(&mut self, v: &Valid, bus: &BusPorts, dds: &DdsPorts, now: u64, woken: Woken) {
        // The status tick also takes from DDS whatever the poll reported or not: a missed
        // edge costs at most one status period.
        let woken = if now >= self.next_status_ns { Woken::ALL } else { woken };
        if woken.mode && bus.take_mode_events().is_err() {
            self.counters.bus_errors += 1;
        }
        self.drain_bus(bus, dds);
        if woken.cmd_vel {
            self.take_cmd_vel(bus, dds, now);
        }
        self.take_calls(bus, dds, now, woken.calls);
        if now >= self.next_drain_ns {
            self.next_drain_ns = now.max(self.next_drain_ns) + self.drain_period_ns;
        }
        // What this pass sends goes out back to back: RustDDS's event loop, woken by the
        // first write, finds the others queued rather than being woken again for each.
        let light = std::mem::take(&mut self.light);
        for s in &light {
            let m = v.light.illuminance(&v.names, s, self.offset.stamp(s.t_read_ns));
            if dds.illuminance(m) {
                self.counters.illuminance_published += 1;
            } else {
                self.counters.dds_write_errors += 1;
            }
        }
        self.light = light;
        self.light.clear();
        if now >= self.next_odom_ns {
            self.next_odom_ns = now.max(self.next_odom_ns) + v.odom_period_ns;
            if self.odom.t_ns() != 0 && now.saturating_sub(self.odom.t_ns()) < WHEEL_STALE_NS {
                let stamp = self.offset.stamp(self.odom.t_ns());
                let failed = dds.odometry(
                    self.odom.odometry(&v.names, stamp),
                    self.odom.transform(&v.names, stamp),
                    self.odom.joint_state(&v.names, stamp),
                );
                self.counters.dds_write_errors += failed;
                self.counters.odom_published += 1;
            }
        }
        if now >= self.next_status_ns {
            self.next_status_ns = now.max(self.next_status_ns) + v.status_period_ns;
            self.offset = clock_offset();
            self.publish_status(v, dds, now);
        }
    }

    fn drain_bus(&mut self, bus: &BusPorts, dds: &DdsPorts) {
        loop {
            match bus.wheel_state() {
                Ok(Some(ws)) => self.odom.update(&ws),
                Ok(None) => break,
                Err(_) => {
                    self.counters.bus_errors += 1;
                    break;
                }
            }
        }
        loop {
            match bus.light() {
                Ok(Some(s)) => self.light.push(s),
                Ok(None) => break,
                Err(_) => {
                    self.counters.bus_errors += 1;
                    break;
                }
            }
        }
        loop {
            match bus.telemetry() {
                Ok(Some(t)) => self.telemetry = Some(t),
                Ok(None) => break,
                Err(_) => {
                    self.counters.bus_errors += 1;
                    break;
                }
            }
        }
        loop {
            match bus.battery() {
                Ok(Some(b)) => self.battery = Some(b),
                Ok(None) => break,
                Err(_) => {
                    self.counters.bus_errors += 1;
                    break;
                }
            }
        }
        loop {
            match bus.mode() {
                Ok(Some(m)) => {
                    if let Some(r) = &mut self.requests
                        && let Some(((i, id), resp)) = r.on_mode(&m)
                        && !dds.answer(i, id, resp)
                    {
                        self.counters.dds_write_errors += 1;
                    }
                    self.mode = Some(m);
                }
                Ok(None) => break,
                Err(_) => {
                    self.counters.bus_errors += 1;
                    break;
                }
            }
        }
    }

    fn take_cmd_vel(&mut self, bus: &BusPorts, dds: &DdsPorts, now: u64) {
        let Some(gate) = &mut self.gate else { return };
        while let Some(msg) = dds.cmd_vel() {
            let Ok(Received { twist: t, stamp, from }) = msg else {
                self.counters.bad_messages += 1;
                continue;
            };
            let msg = CmdVelMsg {
                from,
                stamp,
                linear_x: t.linear.x,
                angular_z: t.angular.z,
                others: [t.linear.y, t.linear.z, t.angular.x, t.angular.y],
            };
            // A stamp is judged against the same clock the bridge's own stamps use.
            match gate.offer(now, self.offset, &msg) {
                Verdict::Accept { twist, t_ns, .. } => {
                    if bus.manual(twist.linear_mps, twist.angular_radps, t_ns).is_ok() {
                        self.counters.manual_sent += 1;
                        self.last_manual_ns = Some(t_ns);
                    } else {
                        self.counters.bus_errors += 1;
                    }
                }
                Verdict::Refuse(why) => {
                    tracing::debug!(?why, "cmd_vel refused");
                }
            }
        }
    }

    fn take_calls(&mut self, bus: &BusPorts, dds: &DdsPorts, now: u64, woken: [bool; SERVICES.len()]) {
        let Some(requests) = &mut self.requests else { return };
        for (i, action) in [ModeAction::Start, ModeAction::Pause, ModeAction::Resume].into_iter().enumerate() {
            debug_assert_eq!(SERVICES[i], action.name());
            if !woken[i] {
                continue;
            }
            while let Some(call) = dds.call(i) {
                let Ok(id) = call else {
                    self.counters.bad_messages += 1;
                    continue;
                };
                match requests.submit((i, id), action, now) {
                    Submitted::Send(request_id) => {
                        if bus.request(action, request_id, now).is_err() {
                            self.counters.bus_errors += 1;
                        }
                    }
                    Submitted::Refuse(resp) => {
                        if !dds.answer(i, id, resp) {
                            self.counters.dds_write_errors += 1;
                        }
                    }
                }
            }
        }
        for ((i, id), resp) in requests.expire(now) {
            warn!("{}", resp.message);
            if !dds.answer(i, id, resp) {
                self.counters.dds_write_errors += 1;
            }
        }
    }

    fn publish_status(&mut self, v: &Valid, dds: &DdsPorts, now: u64) {
        let stamp = self.offset.stamp(now);
        let gate = self.gate.as_ref().map_or(GateCounters::default(), CmdVelGate::counters);
        let inputs = StateInputs {
            mode: self.mode.as_ref(),
            telemetry: self.telemetry.as_ref(),
            now_ns: now,
            gate,
            hardware_id: v.bus.prefix(),
        };
        if !dds.diagnostics(diagnostics(&inputs, stamp)) {
            self.counters.dds_write_errors += 1;
        }
        // The reading is about a second old at most (the motor bridge's period); one older
        // than BATTERY_STALE_NS is not republished as if it were current.
        if let Some(b) = self.battery.filter(|b| now.saturating_sub(b.t_ns) < BATTERY_STALE_NS)
            && !dds.battery(battery_state(b.voltage_v, b.charge_percent / 100.0, self.offset.stamp(b.t_ns)))
        {
            self.counters.dds_write_errors += 1;
        }
    }

    /// At exit: a manual command sent within the deadman is followed by a zero, so the robot
    /// stops now rather than at the daemon's deadman.
    fn stop(&mut self, bus: &BusPorts) {
        let now = monotonic_ns();
        if let Some(t) = self.last_manual_ns
            && now.saturating_sub(t) < lightseek_bus::payload::MANUAL_DEADMAN_NS
            && bus.manual(0.0, 0.0, now).is_err()
        {
            self.counters.bus_errors += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn the_drain_tick_divides_the_odometry_tick_and_waits_at_most_50_ms() {
        // 20 Hz (the default): one tick, one wake-up.
        assert_eq!(drain_period_ns(50 * MS), 50 * MS);
        assert_eq!(drain_period_ns(10 * MS), 10 * MS);
        // Slower odometry: whole fractions of its period, none over 50 ms.
        assert_eq!(drain_period_ns(100 * MS), 50 * MS);
        assert_eq!(drain_period_ns(70 * MS), 35 * MS);
        assert_eq!(drain_period_ns(1000 * MS), 50 * MS);
    }

    #[test]
    fn each_token_marks_its_input() {
        let mut w = Woken::default();
        w.mark(CMD_VEL_TOKEN);
        assert_eq!(w, Woken { cmd_vel: true, ..Woken::default() });
        let mut w = Woken::default();
        w.mark(Token(SERVICE_TOKEN_BASE + 2));
        assert_eq!(w.calls, [false, false, true]);
        w.mark(MODE_TOKEN);
        assert!(w.mode && !w.cmd_vel);
        assert!(w.dds());
        assert!(!Woken { mode: true, ..Woken::default() }.dds());
        // An unknown token marks nothing.
        let mut w = Woken::default();
        w.mark(Token(99));
        assert_eq!(w, Woken::default());
    }
}
