//! The daemon's loop as a sans-IO state machine: every timing decision of the fixed-period
//! loop (the [`Schedule`]'s deadlines and overruns, the late wait for the rhythm's sample, the
//! phase lock, the dead-node scan when a sample is overdue, light-gone, health once a second,
//! rate-limited bus-error logs) made from the `now_ns` its host hands to [`DaemonNode::poll`],
//! with the I/O behind [`DaemonPorts`]. The binary ([`crate::run()`]) polls it on the real
//! clock and iceoryx2; the deterministic harness on a virtual clock and an in-memory bus.
//!
//! One tick, as a poll sees it: at the deadline, drain the light samples; none and the
//! rhythm's sample due ([`Schedule::late_wait_until`]): ask to be polled again when light
//! input arrives or the late wait ends ([`Wake::at_or_input`]), and finish the tick then;
//! otherwise tick at once. The tick: samples into the phase lock and the producer watch, a
//! dead-node scan if a sample is overdue, the newest wheel state, the mode requests and
//! manual commands into the [`ModeMachine`] (a start or resume restarts the controller), the
//! deadman; then, seeking, [`DaemonLoop::step`], send the command, account the cost, send the
//! telemetry; paused or manual, the mode's command instead (no telemetry: the controller did
//! not run). Then take the light events, the mode record when it changed or is due, health
//! when due, and sleep to the next deadline ([`Wake::at`]).

use lightseek_bus::payload::MODE_PERIOD_NS;
use lightseek_bus::{EventSummary, FleetPeer, HealthState, LightSample, ModeAction, OperatingMode, TelemetryFlags};
use lightseek_control::{Control, DriveConfig, TickOutput};
use lightseek_core::{DiffDriveGeometry, DriveLimits};
use lightseek_runtime::{ProducerWatch, Wake};
use tracing::{info, warn};

use crate::daemon_loop::{DaemonLoop, PEER_BUFFER};
use crate::mode::{Effect, ModeMachine, source_name};
use crate::ports::DaemonPorts;
use crate::schedule::Schedule;
use crate::valid::ValidDaemonConfig;

/// Light samples one tick can take: the topic's whole subscriber buffer.
pub const LIGHT_BUFFER: usize = lightseek_bus::qos::LIGHT.data.subscriber_buffer_size;
/// A light sample this late (and a quarter sample interval) triggers a dead-node scan: the
/// sensor-driver's wake-up jitter on a loaded machine stays below it.
pub const LIGHT_OVERDUE_SLACK_NS: u64 = 2_000_000;
/// Health goes out at the first tick and then at the first tick at least this long after
/// the last one.
pub const HEALTH_PERIOD_NS: u64 = 1_000_000_000;
/// Manual commands one tick takes at most (the topic's subscriber buffer holds as many): a
/// flood cannot stretch a tick.
pub const MODE_INPUTS_PER_TICK: usize = 16;
/// Mode requests one tick takes at most (more wait for the next tick): each is echoed in a
/// `ModeState` of its own and the tick may publish one more, so a requester's subscriber
/// buffer on `mode` holds every record of the tick.
pub const REQUESTS_PER_TICK: usize = lightseek_bus::qos::MODE.data.subscriber_buffer_size - 1;

/// Where the loop is between polls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Not polled yet: the schedule starts at the first poll (after the host's set-up, or
    /// the set-up time would count as overruns).
    Start,
    /// Sleeping until the schedule's current deadline.
    Sleep,
    /// The current deadline's tick waits, until `until_ns` at the latest, for its late
    /// sample; `missed` periods were counted when it woke.
    LateWait { until_ns: u64, missed: u64 },
}

/// The daemon's loop between polls: the per-tick state ([`DaemonLoop`]), the schedule, the
/// light producer's watch and the light buffer. No clock, no sleep, no allocation per poll.
///
/// A host polls it once at the start (the schedule starts there), then waits as each returned
/// [`Wake`] says and polls again with the time it woke; "input" is the light topic's next
/// sample or event. It stops only while not [`mid_tick`](Self::mid_tick), with
/// [`stop`](Self::stop). `daemon/tests/node.rs` hosts it on a fake bus in virtual time.
#[derive(Debug)]
pub struct DaemonNode {
    state: DaemonLoop,
    /// The operating mode: whether the controller, the manual path or nothing drives.
    mode: ModeMachine,
    next_mode_ns: u64,
    period_ns: u64,
    schedule: Schedule,
    /// The sensor's rhythm: once a sample is overdue, ask the bus whether the driver died.
    sensor: ProducerWatch,
    /// Every light sample since the last tick (the topic's subscriber buffer holds as many).
    light_buf: [LightSample; LIGHT_BUFFER],
    /// Every fleet report since the last tick.
    peer_buf: [FleetPeer; PEER_BUFFER],
    phase: Phase,
    next_health_ns: u64,
    /// The phase lock's state as last logged.
    locked: bool,
    bus_errors: u64,
    ticks: u64,
    /// The last tick's output and how many light samples it took (the harness judges a run
    /// by them, as the offline simulator does by the bare tick's).
    last: Option<(TickOutput, usize)>,
}

impl DaemonNode {
    /// The daemon of `cfg`, with `now_ns` as t = 0 of the controller's clock. The schedule
    /// starts at the first [`poll`](Self::poll).
    pub fn new(cfg: &ValidDaemonConfig, now_ns: u64) -> Self {
        let (geometry, limits) = match cfg.controller().drive() {
            DriveConfig::DiffDrive { geometry, limits, .. } => (*geometry, *limits),
            // Validation refuses a holonomic drive; the Burger's limits would be the safe ones.
            DriveConfig::Holonomic {} => (DiffDriveGeometry::default(), DriveLimits::default()),
        };
        DaemonNode {
            state: DaemonLoop::new(cfg, now_ns),
            mode: ModeMachine::new(cfg.start_mode(), geometry, limits, cfg.period_ns(), now_ns),
            next_mode_ns: now_ns,
            period_ns: cfg.period_ns(),
            schedule: Schedule::new(cfg.period_ns(), now_ns),
            sensor: ProducerWatch::new(LIGHT_OVERDUE_SLACK_NS),
            light_buf: [LightSample::zeroed(); LIGHT_BUFFER],
            peer_buf: [FleetPeer::zeroed(); PEER_BUFFER],
            phase: Phase::Start,
            next_health_ns: now_ns,
            locked: false,
            bus_errors: 0,
            ticks: 0,
            last: None,
        }
    }

    /// Runs what is due at `now_ns` and says when to poll again: the next deadline
    /// ([`Wake::at`]), or, while a tick waits for its late sample, the end of that wait or
    /// the light topic's next event, whichever comes first ([`Wake::at_or_input`]). The first
    /// poll starts the schedule (first deadline one period later) and ticks nothing; a poll
    /// before the deadline does nothing. A poll a whole period or more after the deadline
    /// counts the missed periods as overruns and restarts the grid from there.
    pub fn poll(&mut self, now_ns: u64, ports: &mut impl DaemonPorts) -> Wake {
        match self.phase {
            Phase::Start => {
                self.schedule = Schedule::new(self.schedule.period_ns(), now_ns);
                self.next_health_ns = now_ns;
                self.sleep()
            }
            Phase::Sleep if now_ns < self.schedule.deadline_ns() => Wake::at(self.schedule.deadline_ns()),
            Phase::Sleep => {
                let missed = self.schedule.woke(now_ns);
                let kept = self.drain_light(ports);
                if kept == 0
                    && let Some(until_ns) = self.schedule.late_wait_until()
                    && now_ns < until_ns
                {
                    // The rhythm's sample is late: wait for it (bounded) rather than a whole period.
                    self.phase = Phase::LateWait { until_ns, missed };
                    return Wake::at_or_input(until_ns);
                }
                self.tick(now_ns, missed, kept, ports)
            }
            Phase::LateWait { until_ns, missed } => match self.late_sample(now_ns, until_ns, ports) {
                Some(kept) => self.tick(now_ns, missed, kept, ports),
                None => Wake::at_or_input(until_ns),
            },
        }
    }

    /// The way out, at `now_ns`: a zero command flagged STOPPED (`t_tick_ns` = `now_ns`,
    /// `t_ns` from [`DaemonPorts::now_ns`]), then a last health sample in state Stopping
    /// (stamped from [`DaemonPorts::now_ns`] after the command went out). Send errors are
    /// logged; there is nothing else to do about them.
    pub fn stop(&mut self, now_ns: u64, ports: &mut impl DaemonPorts) {
        info!(overruns = self.schedule.overruns(), "stopping: commanding zero");
        let mut stop = Control::stop_command(now_ns);
        stop.t_ns = ports.now_ns();
        if let Err(e) = ports.send_command(stop) {
            warn!("could not send the stop command: {e}");
        }
        let mut h = self.state.health(ports.commands_published(), ports.now_ns());
        h.state = HealthState::Stopping.code();
        if let Err(e) = ports.send_health(h) {
            warn!("could not send the last health sample: {e}");
        }
    }

    /// True while a tick is in progress (waiting for its late sample): a host stops only
    /// between ticks, so that every tick it began sends its command.
    pub fn mid_tick(&self) -> bool {
        matches!(self.phase, Phase::LateWait { .. })
    }

    /// Ticks completed (a host feeds its watchdog once per tick).
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The per-tick state (controller, stale input, counters).
    pub fn daemon_loop(&self) -> &DaemonLoop {
        &self.state
    }

    /// The operating mode.
    pub fn mode(&self) -> &ModeMachine {
        &self.mode
    }

    /// The schedule (current deadline, overruns, phase lock).
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// The light producer's watch (its rhythm, the scans so far).
    pub fn sensor_watch(&self) -> &ProducerWatch {
        &self.sensor
    }

    /// Bus errors seen so far.
    pub fn bus_errors(&self) -> u64 {
        self.bus_errors
    }

    /// The last completed tick, if it ran the controller (seeking or found): its output
    /// (command and telemetry as sent) and the light samples it took, oldest first. `None`
    /// after a tick paused or manual.
    pub fn last_tick(&self) -> Option<(&TickOutput, &[LightSample])> {
        self.last.as_ref().map(|(out, kept)| (out, &self.light_buf[..*kept]))
    }

    /// Advances the schedule to its next deadline and sleeps until then.
    fn sleep(&mut self) -> Wake {
        self.phase = Phase::Sleep;
        Wake::at(self.schedule.next_deadline())
    }

    /// In the late wait, woken at `now_ns` by light input or the wait's end: how many
    /// samples the tick takes, or `None` to keep waiting. A departed or dead publisher ends
    /// the wait (and zeroes, as [`Self::take_light_events`] does).
    fn late_sample(&mut self, now_ns: u64, until_ns: u64, ports: &mut impl DaemonPorts) -> Option<usize> {
        match ports.take_light_events() {
            Ok(events) if events.publisher_gone() => {
                self.on_light_events(events, now_ns);
                return Some(self.drain_light(ports));
            }
            Ok(_) => {}
            Err(e) => {
                self.log_bus_error(&e);
                return Some(0);
            }
        }
        let kept = self.drain_light(ports);
        (kept > 0 || now_ns >= until_ns).then_some(kept)
    }

    /// The tick of the current deadline at `now_ns`, with the first `kept` samples of the
    /// light buffer and `missed` periods counted at its wake; then sleep to the next deadline.
    fn tick(&mut self, now_ns: u64, missed: u64, kept: usize, ports: &mut impl DaemonPorts) -> Wake {
        for s in &self.light_buf[..kept] {
            self.schedule.sample(s.t_read_ns);
            self.sensor.arrived(s.t_read_ns);
        }
        if kept == 0 && self.sensor.scan_due(now_ns) {
            let dead = ports.scan_dead_nodes();
            self.sensor.scanned(now_ns, dead);
            // A dead driver's PUBLISHER_DEAD is on our listener now (this scan or another
            // process' sent it): zero from this very tick.
            self.take_light_events(now_ns, ports);
        }
        self.log_phase_lock();
        let wheels = match ports.receive_wheels() {
            Ok(w) => w,
            Err(e) => {
                self.log_bus_error(&e);
                None
            }
        };
        self.take_mode_inputs(now_ns, ports);
        if self.mode.deadman(now_ns) {
            warn!("manual source silent for 0.5 s: commanding zero, paused");
        }
        let peers = match ports.drain_peers(&mut self.peer_buf) {
            Ok(d) => d.kept,
            Err(e) => {
                self.log_bus_error(&e);
                0
            }
        };
        self.state.take_peers(&self.peer_buf[..peers]);
        let light = &self.light_buf[..kept];
        if self.mode.seeking() {
            let mut out = self.state.step(now_ns, light, wheels);
            out.command.t_ns = ports.now_ns();
            if let Err(e) = ports.send_command(out.command) {
                self.log_bus_error(&e);
            }
            let cost_ns = ports.now_ns().saturating_sub(now_ns);
            out.telemetry.t_ns = ports.now_ns();
            self.state.account(&mut out.telemetry, self.schedule.overruns(), missed, cost_ns);
            if let Err(e) = ports.send_telemetry(out.telemetry) {
                self.log_bus_error(&e);
            }
            let mut estimate = self.state.estimate();
            estimate.t_ns = ports.now_ns();
            if let Err(e) = ports.send_estimate(estimate) {
                self.log_bus_error(&e);
            }
            self.mode.controller_found(out.telemetry.flags.contains(TelemetryFlags::SOURCE_FOUND), now_ns);
            match out.stale_changed {
                Some(true) => warn!("light input stale: commanding zero until samples return"),
                Some(false) => info!("light input fresh: seeking"),
                None => {}
            }
            self.last = Some((out, kept));
        } else {
            let stale_changed = self.state.idle(now_ns, light, wheels);
            let mut command = self.mode.command(now_ns);
            command.t_ns = ports.now_ns();
            if let Err(e) = ports.send_command(command) {
                self.log_bus_error(&e);
            }
            match stale_changed {
                Some(true) => warn!(mode = self.mode.mode().name(), "light input stale"),
                Some(false) => info!(mode = self.mode.mode().name(), "light input fresh"),
                None => {}
            }
            self.last = None;
        }
        // Off the command's path: keep the light events drained, so a departure seen now is
        // a departure of the current driver, not of one long gone.
        self.take_light_events(now_ns, ports);
        if self.mode.take_changed() || now_ns >= self.next_mode_ns {
            self.send_mode(now_ns, ports);
        }
        if now_ns >= self.next_health_ns {
            self.next_health_ns = now_ns + HEALTH_PERIOD_NS;
            if let Err(e) = ports.send_health(self.state.health(ports.commands_published(), now_ns)) {
                self.log_bus_error(&e);
            }
        }
        self.ticks += 1;
        self.sleep()
    }

    /// Publishes the mode record now (stamped from the ports' clock) and restarts its 10 Hz
    /// period.
    fn send_mode(&mut self, now_ns: u64, ports: &mut impl DaemonPorts) {
        self.mode.take_changed();
        // Half a tick early, so the records stay on the grid at 10 Hz.
        self.next_mode_ns = now_ns + MODE_PERIOD_NS - self.period_ns / 2;
        let mut state = self.mode.state();
        state.t_ns = ports.now_ns();
        if let Err(e) = ports.send_mode(state) {
            self.log_bus_error(&e);
        }
    }

    /// Every mode request (at most [`REQUESTS_PER_TICK`]), then every manual command (at most
    /// [`MODE_INPUTS_PER_TICK`]), that arrived into the mode machine. Each request is echoed
    /// in a record of its own, so every requester of the tick finds its id. A start or resume
    /// restarts the controller with this tick one period after its t = 0, as the daemon's
    /// first tick is: once per tick however many asked. The first request of a tick is logged,
    /// the others counted in one line.
    fn take_mode_inputs(&mut self, now_ns: u64, ports: &mut impl DaemonPorts) {
        let mut restart = false;
        let mut handled = 0_usize;
        for _ in 0..REQUESTS_PER_TICK {
            let req = match ports.receive_request() {
                Ok(Some(req)) => req,
                Ok(None) => break,
                Err(e) => {
                    self.log_bus_error(&e);
                    break;
                }
            };
            let before = self.mode.mode();
            restart |= self.mode.request(now_ns, &req) == Effect::RestartController;
            self.send_mode(now_ns, ports);
            handled += 1;
            if handled == 1 {
                info!(
                    action = ModeAction::name_of(req.action),
                    source = source_name(req.source),
                    id = req.request_id,
                    from = before.name(),
                    to = self.mode.mode().name(),
                    "mode request"
                );
            }
        }
        if handled > 1 {
            info!(more = handled - 1, to = self.mode.mode().name(), "more mode requests in the same tick, each echoed");
        }
        if restart {
            self.state.restart(now_ns.saturating_sub(self.period_ns));
        }
        for _ in 0..MODE_INPUTS_PER_TICK {
            let (sender, cmd) = match ports.receive_manual() {
                Ok(Some(received)) => received,
                Ok(None) => break,
                Err(e) => {
                    self.log_bus_error(&e);
                    break;
                }
            };
            let before = self.mode.mode();
            let verdict = self.mode.manual(now_ns, sender, &cmd);
            if before != OperatingMode::Manual && self.mode.mode() == OperatingMode::Manual {
                info!(
                    source = source_name(cmd.source),
                    sender = format_args!("{sender:x}"),
                    from = before.name(),
                    "manual command: taking over"
                );
            }
            let refused = self.mode.state().manual_refused;
            if !verdict.drives() && (refused == 1 || refused.is_multiple_of(1000)) {
                warn!(
                    source = source_name(cmd.source),
                    sender = format_args!("{sender:x}"),
                    ?verdict,
                    refused,
                    "manual command refused"
                );
            }
        }
    }

    /// Logs the phase lock's changes (locked to the samples, or free-running).
    fn log_phase_lock(&mut self) {
        let lock = self.schedule.phase_lock();
        if lock.is_locked() == self.locked {
            return;
        }
        self.locked = !self.locked;
        let interval_ms = lock.sample_interval_ns().map_or(0.0, |i| i as f64 / 1e6);
        if self.locked {
            info!(sample_interval_ms = interval_ms, "tick phase locked to the light samples");
        } else {
            info!("tick free-running (light samples stopped or do not come every whole number of ticks)");
        }
    }

    /// Every light sample since the last drain into the buffer, oldest first; how many.
    fn drain_light(&mut self, ports: &mut impl DaemonPorts) -> usize {
        match ports.drain_light(&mut self.light_buf) {
            Ok(d) => {
                if d.dropped > 0 {
                    warn!(dropped = d.dropped, "light samples arrived faster than the loop drains them");
                }
                d.kept
            }
            Err(e) => {
                self.log_bus_error(&e);
                0
            }
        }
    }

    /// Drains the light topic's events ([`Self::on_light_events`]).
    fn take_light_events(&mut self, now_ns: u64, ports: &mut impl DaemonPorts) {
        match ports.take_light_events() {
            Ok(events) => self.on_light_events(events, now_ns),
            Err(e) => self.log_bus_error(&e),
        }
    }

    /// A departed or dead light publisher zeroes the commands until a newer sample arrives.
    fn on_light_events(&mut self, events: EventSummary, now_ns: u64) {
        if !events.publisher_gone() {
            return;
        }
        if !self.state.is_stale() {
            warn!(
                dead = events.publisher_dead > 0,
                "light publisher gone (sensor-driver stopped or died): commanding zero"
            );
        }
        self.state.light_gone(now_ns);
    }

    /// Logs the first bus error and then every 1000th, so a broken bus cannot flood the journal.
    fn log_bus_error(&mut self, e: &dyn std::fmt::Display) {
        self.bus_errors += 1;
        if self.bus_errors == 1 || self.bus_errors.is_multiple_of(1000) {
            warn!(count = self.bus_errors, "bus error: {e}");
        }
    }
}
