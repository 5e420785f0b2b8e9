//! The daemon's loop ([`DaemonNode`]) in virtual time, on a fake bus: the 10 ms grid, overruns,
//! the late wait, light-gone, the dead-node scan, the health cadence and the way out, with
//! the numbers the real loop gives. Milliseconds of wall time, no iceoryx2.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use std::collections::VecDeque;
use std::convert::Infallible;

use lightseek_bus::payload::counters;
use lightseek_bus::{
    CommandFlags, CommandSource, Drained, EscTelemetry, EventSummary, FleetPeer, GradientEstimate, Health, HealthState,
    LightSample, ManualCommand, ModeAction, ModeCause, ModeRequest, ModeState, OperatingMode, RequestResult,
    TelemetryFlags, WheelCommand, WheelState,
};
use lightseek_daemon::{DaemonConfig, DaemonNode, DaemonPorts, StartMode};
use lightseek_runtime::Wake;
use lightseek_tb3::{DiffDriveGeometry, Twist, twist_to_wheels};

const MS: u64 = 1_000_000;
/// What each read of the fake's clock adds: the modelled cost of the work between stamps.
const STAMP_STEP_NS: u64 = 20_000;

/// The bus and clock as the node sees them: samples delivered and not yet drained, events
/// not yet taken, and everything the node sent.
#[derive(Default)]
struct FakePorts {
    /// The poll's time; each [`DaemonPorts::now_ns`] read advances it by [`STAMP_STEP_NS`].
    clock_ns: u64,
    light: VecDeque<LightSample>,
    light_seq: u64,
    /// Read time of the last sample published.
    last_read_ns: u64,
    events: EventSummary,
    wheels: Option<WheelState>,
    commands: Vec<WheelCommand>,
    telemetry: Vec<EscTelemetry>,
    estimates: Vec<GradientEstimate>,
    /// Fleet reports delivered and not yet drained.
    peers: VecDeque<FleetPeer>,
    health: Vec<Health>,
    /// Mode requests and manual commands delivered and not yet taken.
    requests: VecDeque<ModeRequest>,
    manual: VecDeque<(u128, ManualCommand)>,
    modes: Vec<ModeState>,
    /// When each dead-node scan ran (the poll's time).
    scans_ns: Vec<u64>,
    /// The light publisher's process is dead: the next scan finds it and its PUBLISHER_DEAD.
    publisher_dead: bool,
    poll_ns: u64,
}

impl FakePorts {
    /// The light publisher sends a sample read at `t_read_ns`.
    fn publish_light(&mut self, t_read_ns: u64) {
        self.light_seq += 1;
        self.last_read_ns = t_read_ns;
        let mut s = LightSample::zeroed();
        (s.seq, s.t_read_ns, s.t_publish_ns) = (self.light_seq, t_read_ns, t_read_ns);
        s.value = 100.0 + 30.0 * (self.light_seq as f64 * 0.1).sin();
        self.light.push_back(s);
        self.events.samples_sent += 1;
    }
}

/// Like a bus subscriber's drain: the newest `buf.len()` queued items into `buf`, the older
/// ones counted as dropped.
fn drain_newest<T>(queue: &mut VecDeque<T>, buf: &mut [T]) -> Drained {
    let dropped = queue.len().saturating_sub(buf.len());
    queue.drain(..dropped);
    let kept = queue.len();
    for (slot, item) in buf.iter_mut().zip(queue.drain(..)) {
        *slot = item;
    }
    Drained { kept, dropped }
}

impl DaemonPorts for FakePorts {
    type Error = Infallible;

    fn now_ns(&mut self) -> u64 {
        self.clock_ns += STAMP_STEP_NS;
        self.clock_ns
    }

    fn drain_light(&mut self, buf: &mut [LightSample]) -> Result<Drained, Infallible> {
        Ok(drain_newest(&mut self.light, buf))
    }

    fn take_light_events(&mut self) -> Result<EventSummary, Infallible> {
        Ok(std::mem::take(&mut self.events))
    }

    fn receive_wheels(&mut self) -> Result<Option<WheelState>, Infallible> {
        Ok(self.wheels.take())
    }

    fn send_command(&mut self, mut command: WheelCommand) -> Result<(), Infallible> {
        command.seq = self.commands.len() as u64 + 1;
        self.commands.push(command);
        Ok(())
    }

    fn commands_published(&self) -> u64 {
        self.commands.len() as u64
    }

    fn send_telemetry(&mut self, telemetry: EscTelemetry) -> Result<(), Infallible> {
        self.telemetry.push(telemetry);
        Ok(())
    }

    fn send_estimate(&mut self, estimate: GradientEstimate) -> Result<(), Infallible> {
        self.estimates.push(estimate);
        Ok(())
    }

    fn drain_peers(&mut self, buf: &mut [FleetPeer]) -> Result<Drained, Infallible> {
        Ok(drain_newest(&mut self.peers, buf))
    }

    fn send_health(&mut self, health: Health) -> Result<(), Infallible> {
        self.health.push(health);
        Ok(())
    }

    fn receive_request(&mut self) -> Result<Option<ModeRequest>, Infallible> {
        Ok(self.requests.pop_front())
    }

    fn receive_manual(&mut self) -> Result<Option<(u128, ManualCommand)>, Infallible> {
        Ok(self.manual.pop_front())
    }

    fn send_mode(&mut self, state: ModeState) -> Result<(), Infallible> {
        self.modes.push(state);
        Ok(())
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        self.scans_ns.push(self.poll_ns);
        if std::mem::take(&mut self.publisher_dead) {
            self.events.publisher_dead += 1;
            return 1;
        }
        0
    }
}

/// The node at 100 Hz (tb3 preset) on the fake bus, driven like its host drives it.
struct Sim {
    node: DaemonNode,
    ports: FakePorts,
    wake: Wake,
    /// Every poll's time and the wake it returned.
    polls: Vec<(u64, Wake)>,
}

impl Sim {
    /// Made at t = 0, seeking from the start, and polled once there (the schedule starts).
    fn start() -> Sim {
        Sim::start_in(StartMode::Seeking)
    }

    /// Made at t = 0 in `mode` and polled once there.
    fn start_in(mode: StartMode) -> Sim {
        let cfg = DaemonConfig { start_mode: mode, ..DaemonConfig::default() }.validate().unwrap();
        let mut ports = FakePorts::default();
        let mut node = DaemonNode::new(&cfg, 0);
        let wake = node.poll(0, &mut ports);
        Sim { node, ports, wake, polls: vec![(0, wake)] }
    }

    fn poll(&mut self, t_ns: u64) -> Wake {
        (self.ports.clock_ns, self.ports.poll_ns) = (t_ns, t_ns);
        self.wake = self.node.poll(t_ns, &mut self.ports);
        self.polls.push((t_ns, self.wake));
        self.wake
    }

    /// Polls as the host does (at each wake, earlier on light input when the wake allows it)
    /// until `end_ns`; the light publisher sends a sample read (and delivered) at each time
    /// `sample_at` gives, in order, until it gives `None`.
    fn run_until(&mut self, end_ns: u64, mut sample_at: impl FnMut() -> Option<u64>) {
        let mut next = sample_at();
        loop {
            let t = match next {
                Some(s) if self.wake.on_input && s < self.wake.at_ns => s,
                _ => self.wake.at_ns,
            };
            if t > end_ns {
                return;
            }
            while let Some(s) = next.filter(|s| *s <= t) {
                self.ports.publish_light(s);
                next = sample_at();
            }
            self.poll(t);
        }
    }
}

/// Samples every 20 ms, each read 0.1 ms before a tick of the 10 ms grid (where the phase
/// lock keeps the grid: 0.1 ms after the arrival), from 9.9 ms; `late(k)` delays sample `k`.
fn rhythm(count: u64, late: impl Fn(u64) -> u64) -> impl FnMut() -> Option<u64> {
    let mut k = 0;
    move || {
        let t = (k < count).then(|| 9_900_000 + k * 20 * MS + late(k));
        k += 1;
        t
    }
}

#[test]
fn ticks_on_the_10_ms_grid() {
    let mut sim = Sim::start();
    assert_eq!(sim.wake, Wake::at(10 * MS), "first deadline one period after the start");
    // A poll before the deadline does nothing.
    assert_eq!(sim.poll(4 * MS), Wake::at(10 * MS));
    assert!(sim.ports.commands.is_empty());
    sim.run_until(1_000 * MS, || None);
    let cmds = &sim.ports.commands;
    assert_eq!(cmds.len(), 100);
    for (k, c) in cmds.iter().enumerate() {
        assert_eq!(c.t_tick_ns, (k as u64 + 1) * 10 * MS);
        // No light yet: zero, flagged stale.
        assert!(c.is_zero_speed() && c.flags.contains(CommandFlags::STALE_INPUT));
    }
    assert_eq!(sim.wake, Wake::at(1_010 * MS));
    assert_eq!(sim.node.ticks(), 100);
    assert_eq!(sim.node.schedule().overruns(), 0);
}

#[test]
fn stamps_and_the_tick_cost_come_from_the_ports_clock() {
    let mut sim = Sim::start();
    sim.poll(10 * MS);
    // Three reads of the fake's clock, 20 us apart: the command's stamp, the end of the
    // command's send (the cost), the telemetry's stamp.
    assert_eq!(sim.ports.commands[0].t_ns, 10 * MS + 20_000);
    let tele = &sim.ports.telemetry[0];
    assert_eq!(tele.tick_cost_ns, 40_000);
    assert_eq!(tele.t_ns, 10 * MS + 60_000);
}

#[test]
fn a_late_poll_counts_the_missed_periods_and_restarts_the_grid() {
    let mut sim = Sim::start();
    sim.poll(10 * MS);
    sim.poll(20 * MS);
    // The 30 ms deadline is polled at 45 ms: one whole period missed.
    assert_eq!(sim.poll(45 * MS), Wake::at(50 * MS), "the grid restarts at 40 ms, next tick at 50 ms");
    let tele = sim.ports.telemetry.last().unwrap();
    assert_eq!(tele.overruns, 1);
    assert!(tele.flags.contains(TelemetryFlags::OVERRUN));
    assert_eq!(sim.ports.commands.last().unwrap().t_tick_ns, 45 * MS);
    sim.poll(50 * MS);
    let tele = sim.ports.telemetry.last().unwrap();
    assert_eq!(tele.overruns, 1);
    assert!(!tele.flags.contains(TelemetryFlags::OVERRUN));
    assert_eq!(sim.node.schedule().overruns(), 1);
}

#[test]
fn a_late_sample_is_waited_for_and_taken_by_its_own_tick() {
    let mut sim = Sim::start();
    // Sample 40 (due 809.9 ms) comes 0.6 ms late, 0.5 ms after its tick's deadline; sample
    // 45 (due 909.9 ms) 2.1 ms late, past the 1.25 ms late wait.
    let late = |k| match k {
        40 => 600_000,
        45 => 2_100_000,
        _ => 0,
    };
    sim.run_until(1_000 * MS, rhythm(60, late));
    assert!(sim.node.schedule().phase_lock().is_locked());
    let wake_of = |t: u64| sim.polls.iter().find(|(at, _)| *at == t).map(|(_, w)| *w);
    // The 810 ms tick finds nothing and waits up to 811.25 ms or the light's next event.
    assert_eq!(wake_of(810 * MS), Some(Wake::at_or_input(811_250_000)));
    // The sample came at 810.5 ms: that poll took it and ticked, back on the grid.
    assert_eq!(wake_of(810_500_000), Some(Wake::at(820 * MS)));
    let tick_of = |t: u64| sim.ports.commands.iter().find(|c| c.t_tick_ns == t).unwrap();
    assert_eq!(tick_of(810_500_000).t_sample_ns, 810_500_000);
    assert!(!tick_of(810_500_000).flags.contains(CommandFlags::STALE_INPUT));
    // Sample 45 missed the 910 ms tick's wait: that tick ran at 911.25 ms without it and the
    // 920 ms tick took it.
    assert_eq!(wake_of(910 * MS), Some(Wake::at_or_input(911_250_000)));
    assert_eq!(tick_of(911_250_000).t_sample_ns, 0);
    assert_eq!(tick_of(920 * MS).t_sample_ns, 912 * MS);
    // Off the rhythm's ticks (odd 10 ms), nothing is due and nothing is waited for.
    assert_eq!(wake_of(820 * MS), Some(Wake::at(830 * MS)));
    // Every tick of the second (after the lock) ran on its grid point or in its late wait.
    assert_eq!(sim.node.schedule().overruns(), 0);
}

#[test]
fn publisher_gone_zeroes_the_next_command_and_a_new_sample_clears_it() {
    let mut sim = Sim::start();
    // The last sample is read at 509.9 ms and taken by the 510 ms tick.
    sim.run_until(510 * MS, rhythm(26, |_| 0));
    assert_eq!(sim.ports.commands.last().unwrap().t_sample_ns, 509_900_000);
    // The sensor-driver stops at 515 ms: its PUBLISHER_DISCONNECTED is on the light topic.
    sim.ports.events.publisher_disconnected += 1;
    // The 520 ms tick (no sample due) sends its command, then takes the event (off the
    // command's path).
    assert_eq!(sim.poll(520 * MS), Wake::at(530 * MS));
    let before = sim.ports.commands.len();
    assert!(!sim.ports.commands[before - 1].flags.contains(CommandFlags::STALE_INPUT), "seeking");
    // The 530 ms tick still waits for the rhythm's sample (until 531.25 ms); the very next
    // command, sent then, is zero, flagged stale, its telemetry LIGHT_GONE: the controller's
    // own timeout (60 ms after 509.9 ms) is not due for another 38 ms.
    sim.run_until(535 * MS, || None);
    assert_eq!(sim.ports.commands.len(), before + 1);
    let zero = sim.ports.commands.last().unwrap();
    assert_eq!(zero.t_tick_ns, 531_250_000);
    assert!(zero.is_zero_speed() && zero.flags.contains(CommandFlags::STALE_INPUT));
    assert!(sim.ports.telemetry.last().unwrap().flags.contains(TelemetryFlags::LIGHT_GONE));
    // A sample read after the departure (a new driver) clears it at once.
    sim.ports.publish_light(538 * MS);
    sim.run_until(540 * MS, || None);
    let back = sim.ports.commands.last().unwrap();
    assert_eq!(back.t_tick_ns, 540 * MS);
    assert!(!back.flags.contains(CommandFlags::STALE_INPUT));
    assert!(!sim.ports.telemetry.last().unwrap().flags.contains(TelemetryFlags::LIGHT_GONE));
}

#[test]
fn publisher_gone_during_the_late_wait_zeroes_that_very_tick() {
    let mut sim = Sim::start();
    sim.run_until(800 * MS, rhythm(40, |_| 0));
    assert_eq!(sim.poll(810 * MS), Wake::at_or_input(811_250_000), "the 809.9 ms sample is late");
    // The driver stops at 810.3 ms: the event ends the wait and zeroes that tick.
    sim.ports.events.publisher_disconnected += 1;
    assert_eq!(sim.poll(810_300_000), Wake::at(820 * MS));
    let cmd = sim.ports.commands.last().unwrap();
    assert_eq!(cmd.t_tick_ns, 810_300_000);
    assert!(cmd.is_zero_speed() && cmd.flags.contains(CommandFlags::STALE_INPUT));
    assert!(sim.ports.telemetry.last().unwrap().flags.contains(TelemetryFlags::LIGHT_GONE));
}

#[test]
fn an_overdue_sample_requests_one_dead_node_scan_and_a_dead_driver_zeroes_that_tick() {
    let mut sim = Sim::start();
    // 20 samples (the rhythm learnt), the last read at 389.9 ms; then the driver is SIGKILLed.
    sim.run_until(400 * MS, rhythm(20, |_| 0));
    assert_eq!(sim.node.sensor_watch().interval_ns(), Some(20 * MS));
    sim.ports.publisher_dead = true;
    // Overdue at 389.9 + 20 + 5 = 414.9 ms. The 410 ms tick waits for its sample until
    // 411.25 ms and scans nothing; the 420 ms tick (locked still, so it waits again until
    // 421.25 ms) is the first past it: one scan, which finds the dead driver, and its
    // PUBLISHER_DEAD zeroes that very tick.
    sim.run_until(420 * MS, || None);
    assert!(sim.ports.scans_ns.is_empty());
    assert_eq!(sim.wake, Wake::at_or_input(421_250_000));
    sim.run_until(421_250_000, || None);
    assert_eq!(sim.ports.scans_ns, [421_250_000]);
    let cmd = sim.ports.commands.last().unwrap();
    assert_eq!(cmd.t_tick_ns, 421_250_000);
    assert!(cmd.is_zero_speed() && cmd.flags.contains(CommandFlags::STALE_INPUT));
    assert!(sim.ports.telemetry.last().unwrap().flags.contains(TelemetryFlags::LIGHT_GONE));
    // Then every half interval (10 ms) while the input stays overdue.
    sim.run_until(450 * MS, || None);
    assert_eq!(sim.ports.scans_ns.len(), 3, "{:?}", sim.ports.scans_ns);
    assert_eq!(sim.node.sensor_watch().found(), 1);
}

#[test]
fn health_goes_out_once_a_second() {
    let mut sim = Sim::start();
    sim.run_until(3_050 * MS, || None);
    let t: Vec<u64> = sim.ports.health.iter().map(|h| h.t_ns).collect();
    assert_eq!(t, [10 * MS, 1_010 * MS, 2_010 * MS, 3_010 * MS]);
    let last = sim.ports.health.last().unwrap();
    assert_eq!(last.state, HealthState::Degraded.code(), "no light: degraded");
    assert_eq!(last.counters[counters::daemon::TICKS], 301);
    assert_eq!(last.counters[counters::daemon::COMMANDS_PUBLISHED], 301);
}

#[test]
fn stop_sends_a_zero_command_flagged_stopped_then_a_stopping_health_record() {
    let mut sim = Sim::start();
    sim.run_until(500 * MS, rhythm(25, |_| 0));
    let (commands, health) = (sim.ports.commands.len(), sim.ports.health.len());
    sim.ports.clock_ns = 503 * MS;
    sim.node.stop(503 * MS, &mut sim.ports);
    assert_eq!(sim.ports.commands.len(), commands + 1);
    let stop = sim.ports.commands.last().unwrap();
    assert!(stop.is_zero_speed() && stop.flags.contains(CommandFlags::STOPPED));
    assert_eq!((stop.t_tick_ns, stop.t_ns), (503 * MS, 503 * MS + STAMP_STEP_NS));
    assert_eq!(sim.ports.health.len(), health + 1);
    let h = sim.ports.health.last().unwrap();
    assert_eq!(h.state, HealthState::Stopping.code());
    assert_eq!(h.t_ns, 503 * MS + 2 * STAMP_STEP_NS);
    assert_eq!(h.counters[counters::daemon::COMMANDS_PUBLISHED], commands as u64 + 1);
    assert_eq!(sim.ports.telemetry.len(), commands, "no telemetry for the stop command");
}

// ---- operating modes (docs/operating.md) ----

impl Sim {
    /// [`Sim::run_until`] with the sensor's rhythm (every 20 ms, 0.1 ms before a tick) going
    /// on from the last sample published.
    fn run_steady(&mut self, end_ns: u64) {
        let after = self.ports.last_read_ns;
        let mut k = if self.ports.light_seq == 0 { 0 } else { (after - 9_900_000) / (20 * MS) + 1 };
        self.run_until(end_ns, move || {
            let t = 9_900_000 + k * 20 * MS;
            k += 1;
            Some(t)
        });
    }
}

fn request(action: ModeAction, id: u64) -> ModeRequest {
    ModeRequest::new(action, CommandSource::Test, id, 0)
}

/// A manual command from `source`, sent by the publisher whose bus identity is the source's
/// code (one sender per source).
fn manual(source: CommandSource, v_mps: f64, w_radps: f64, t_ns: u64) -> (u128, ManualCommand) {
    (u128::from(source.code()), ManualCommand::new(source, v_mps, w_radps, t_ns))
}

fn command_at(sim: &Sim, t_ns: u64) -> WheelCommand {
    *sim.ports.commands.iter().find(|c| c.t_tick_ns == t_ns).unwrap_or_else(|| panic!("no command at {t_ns}"))
}

fn mode_at(sim: &Sim, t_ns: u64) -> ModeState {
    // The record a tick publishes is stamped after its command (and telemetry): the last one
    // stamped before the next tick.
    *sim.ports
        .modes
        .iter()
        .rev()
        .find(|m| m.t_ns > t_ns && m.t_ns < t_ns + 10 * MS)
        .unwrap_or_else(|| panic!("no mode record for the tick at {t_ns}"))
}

#[test]
fn booting_paused_commands_zero_flagged_stopped_and_runs_no_controller() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(2_000 * MS, rhythm(100, |_| 0));
    assert_eq!(sim.ports.commands.len(), 200);
    for c in &sim.ports.commands {
        assert!(c.is_zero_speed() && c.flags.contains(CommandFlags::STOPPED), "{c:?}");
        assert!(!c.flags.contains(CommandFlags::STALE_INPUT));
    }
    assert!(sim.ports.telemetry.is_empty(), "the controller does not run while paused");
    assert!(sim.node.last_tick().is_none());
    // The mode at the first tick, then every 100 ms.
    let first = sim.ports.modes[0];
    assert_eq!((first.mode, first.cause), (OperatingMode::Paused.code(), ModeCause::Boot.code()));
    assert_eq!((first.t_mode_ns, first.seq), (0, 0));
    let times: Vec<u64> = sim.ports.modes.iter().map(|m| (m.t_ns / MS) * MS).collect();
    assert_eq!(times.len(), 20);
    assert_eq!(times[..3], [10 * MS, 110 * MS, 210 * MS]);
    // The light is fresh: health is running, and counts every tick.
    let h = sim.ports.health.last().unwrap();
    assert_eq!(h.state, HealthState::Running.code());
    assert_eq!(h.counters[counters::daemon::TICKS], 101, "ticks at 10 ms .. 1010 ms");
}

#[test]
fn paused_without_light_is_degraded_as_seeking_is() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(1_050 * MS, || None);
    assert_eq!(sim.ports.health.last().unwrap().state, HealthState::Degraded.code());
}

#[test]
fn start_restarts_the_controller_at_the_next_tick_and_echoes_the_request() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(300 * MS, rhythm(100, |_| 0));
    sim.ports.requests.push_back(request(ModeAction::Start, 42));
    sim.run_steady(1_000 * MS);
    // The first tick after the request (310 ms) runs a fresh controller whose t = 0 is one
    // period before it, as the daemon's first tick is.
    let tele = &sim.ports.telemetry;
    assert_eq!(tele[0].t_tick_ns, 310 * MS);
    assert_eq!((tele[0].tick, tele[0].t0_ns), (1, 300 * MS));
    assert_eq!(tele.len(), 70, "310 .. 1000 ms");
    assert!(!command_at(&sim, 310 * MS).flags.contains(CommandFlags::STOPPED));
    let m = mode_at(&sim, 310 * MS);
    assert_eq!((m.mode, m.cause, m.t_mode_ns), (OperatingMode::Seeking.code(), ModeCause::Request.code(), 310 * MS));
    assert_eq!((m.request_id, m.request_action), (42, ModeAction::Start.code()));
    assert_eq!((m.request_result, m.request_source), (RequestResult::Accepted.code(), CommandSource::Test.code()));
    assert_eq!(m.requests, 1);
}

#[test]
fn pause_zeroes_the_very_next_tick_and_resume_seeks_with_a_fresh_controller() {
    let mut sim = Sim::start();
    sim.run_until(500 * MS, rhythm(200, |_| 0));
    assert_eq!(sim.ports.telemetry.len(), 50);
    sim.ports.requests.push_back(request(ModeAction::Pause, 1));
    sim.run_steady(800 * MS);
    let paused = command_at(&sim, 510 * MS);
    assert!(paused.is_zero_speed() && paused.flags.contains(CommandFlags::STOPPED));
    for c in sim.ports.commands.iter().filter(|c| c.t_tick_ns > 510 * MS) {
        assert!(c.is_zero_speed() && c.flags.contains(CommandFlags::STOPPED));
    }
    assert_eq!(sim.ports.telemetry.len(), 50, "no controller tick while paused");
    assert_eq!(mode_at(&sim, 510 * MS).mode, OperatingMode::Paused.code());
    // A second pause changes nothing; resume seeks again from tick 1.
    sim.ports.requests.push_back(request(ModeAction::Pause, 2));
    sim.run_steady(850 * MS);
    assert_eq!(sim.ports.modes.last().unwrap().request_result, RequestResult::Unchanged.code());
    sim.ports.requests.push_back(request(ModeAction::Resume, 3));
    sim.run_steady(900 * MS);
    let resumed = sim.ports.telemetry.iter().find(|t| t.t_tick_ns == 860 * MS).unwrap();
    assert_eq!((resumed.tick, resumed.t0_ns), (1, 850 * MS));
    // Resume while seeking: unchanged, the controller goes on.
    sim.ports.requests.push_back(request(ModeAction::Resume, 4));
    sim.run_steady(950 * MS);
    assert_eq!(sim.ports.modes.last().unwrap().request_result, RequestResult::Unchanged.code());
    assert_eq!(sim.ports.telemetry.last().unwrap().tick, 10, "860 .. 950 ms, one controller");
    // The health counters go on across the controllers.
    let h = sim.node.daemon_loop().health(0, 0);
    assert_eq!(h.counters[counters::daemon::TICKS], 95);
}

#[test]
fn a_bad_request_is_refused_and_changes_nothing() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.ports.requests.push_back(request(ModeAction::Start, 0));
    let mut unknown = request(ModeAction::Start, 9);
    unknown.action = 77;
    sim.ports.requests.push_back(unknown);
    sim.run_until(100 * MS, || None);
    let m = *sim.ports.modes.last().unwrap();
    assert_eq!((m.mode, m.requests, m.request_id), (OperatingMode::Paused.code(), 2, 9));
    assert_eq!(m.request_result, RequestResult::Refused.code());
    assert!(sim.ports.telemetry.is_empty());
}

#[test]
fn manual_drives_through_the_limits_and_the_deadman_zeroes_within_half_a_second() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(300 * MS, || None);
    // Issued at 305 ms: the 310 ms tick takes it.
    sim.ports.manual.push_back(manual(CommandSource::Ros2, 0.1, 0.5, 305 * MS));
    sim.run_until(310 * MS, || None);
    let c = command_at(&sim, 310 * MS);
    let g = DiffDriveGeometry::default();
    let want = twist_to_wheels(Twist { linear_mps: 0.1, angular_radps: 0.5 }, &g);
    assert_eq!((c.left_radps, c.right_radps), (want.left_radps, want.right_radps));
    assert_eq!((c.linear_mps, c.angular_radps), (0.1, 0.5));
    assert!(c.flags.is_empty(), "{:?}", c.flags);
    let m = mode_at(&sim, 310 * MS);
    assert_eq!((m.mode, m.cause), (OperatingMode::Manual.code(), ModeCause::ManualCommand.code()));
    assert_eq!((m.manual_source, m.manual_linear_mps, m.manual_accepted), (CommandSource::Ros2.code(), 0.1, 1));
    // Nothing more: the command holds until the last tick before 305 + 500 ms.
    sim.run_until(1_000 * MS, || None);
    let last_moving = sim.ports.commands.iter().rev().find(|c| !c.is_zero_speed()).unwrap();
    assert_eq!(last_moving.t_tick_ns, 790 * MS);
    let zero = command_at(&sim, 800 * MS);
    assert!(zero.is_zero_speed() && zero.flags.contains(CommandFlags::STOPPED));
    assert!(zero.t_tick_ns - 305 * MS <= 500 * MS);
    let m = mode_at(&sim, 800 * MS);
    assert_eq!((m.mode, m.cause, m.deadman_stops), (OperatingMode::Paused.code(), ModeCause::Deadman.code(), 1));
    assert!(sim.ports.telemetry.is_empty(), "the deadman pauses, it never seeks");
}

#[test]
fn manual_out_of_range_is_clamped_non_finite_and_stale_are_refused_and_all_are_counted() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(700 * MS, || None);
    sim.ports.manual.push_back(manual(CommandSource::Ros2, f64::NAN, 0.0, 700 * MS));
    sim.ports.manual.push_back(manual(CommandSource::Ros2, 0.1, f64::INFINITY, 700 * MS));
    // Issued 0.5 s before it arrives: as old as the deadman.
    sim.ports.manual.push_back(manual(CommandSource::Ros2, 0.1, 0.0, 210 * MS));
    sim.run_until(710 * MS, || None);
    assert!(command_at(&sim, 710 * MS).is_zero_speed());
    let m = *sim.ports.modes.last().unwrap();
    assert_eq!((m.mode, m.manual_refused, m.manual_accepted), (OperatingMode::Paused.code(), 3, 0));
    // 1 m/s, 10 rad/s: scaled to the Burger's limits with the direction kept.
    sim.ports.manual.push_back(manual(CommandSource::Ros2, 1.0, 10.0, 715 * MS));
    sim.run_until(720 * MS, || None);
    let c = command_at(&sim, 720 * MS);
    assert!(c.flags.contains(CommandFlags::SATURATED));
    let limits = lightseek_tb3::DriveLimits::default();
    assert!(c.linear_mps.abs() <= limits.max_linear_mps && c.angular_radps.abs() <= limits.max_angular_radps);
    assert!(c.left_radps.abs() <= limits.max_wheel_radps + 1e-12);
    assert!(c.right_radps.abs() <= limits.max_wheel_radps + 1e-12);
    assert!((c.angular_radps / c.linear_mps - 10.0).abs() < 1e-9, "direction kept");
    let m = *sim.ports.modes.last().unwrap();
    assert_eq!((m.manual_accepted, m.manual_clamped, m.manual_refused), (1, 1, 3));
}

#[test]
fn a_second_source_is_refused_while_the_first_holds_manual() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(100 * MS, || None);
    sim.ports.manual.push_back(manual(CommandSource::Cli, 0.05, 0.0, 100 * MS));
    sim.ports.manual.push_back(manual(CommandSource::Ros2, -0.1, 0.0, 100 * MS));
    sim.run_until(110 * MS, || None);
    assert_eq!(command_at(&sim, 110 * MS).linear_mps, 0.05);
    let m = *sim.ports.modes.last().unwrap();
    assert_eq!((m.manual_source, m.manual_refused), (CommandSource::Cli.code(), 1));
    // Once the first source's deadman ended manual, the other may take over.
    sim.run_until(700 * MS, || None);
    sim.ports.manual.push_back(manual(CommandSource::Ros2, -0.1, 0.0, 700 * MS));
    sim.run_until(710 * MS, || None);
    assert_eq!(command_at(&sim, 710 * MS).linear_mps, -0.1);
}

#[test]
fn manual_takes_over_from_seeking_and_resume_restarts_the_seek() {
    let mut sim = Sim::start();
    sim.run_until(400 * MS, rhythm(200, |_| 0));
    let seeking_ticks = sim.ports.telemetry.len();
    sim.ports.manual.push_back(manual(CommandSource::Ros2, 0.0, 1.0, 400 * MS));
    sim.run_steady(450 * MS);
    assert_eq!(command_at(&sim, 410 * MS).angular_radps, 1.0);
    assert_eq!(sim.ports.telemetry.len(), seeking_ticks, "the controller stops when manual takes over");
    sim.ports.requests.push_back(request(ModeAction::Resume, 5));
    sim.run_steady(500 * MS);
    let m = mode_at(&sim, 460 * MS);
    assert_eq!((m.mode, m.request_result, m.manual_source), (OperatingMode::Seeking.code(), 1, 0));
    assert_eq!(sim.ports.telemetry.last().unwrap().tick, 5, "460 .. 500 ms on a fresh controller");
}

#[test]
fn two_requests_in_one_tick_are_each_echoed_with_their_result() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(300 * MS, rhythm(100, |_| 0));
    let before = sim.ports.modes.len();
    // Two requesters act within the same 10 ms: a start (id 7) and a resume (id 8).
    sim.ports.requests.push_back(request(ModeAction::Start, 7));
    sim.ports.requests.push_back(request(ModeAction::Resume, 8));
    sim.run_steady(310 * MS);
    let echoed: Vec<(u64, u32, u32)> =
        sim.ports.modes[before..].iter().map(|m| (m.request_id, m.request_result, m.mode)).collect();
    let seeking = OperatingMode::Seeking.code();
    assert_eq!(
        echoed,
        [(7, RequestResult::Accepted.code(), seeking), (8, RequestResult::Unchanged.code(), seeking)],
        "one record per request, in order"
    );
    assert_eq!(sim.ports.modes.last().unwrap().requests, 2);
}

#[test]
fn a_flood_of_starts_restarts_the_controller_once_and_echoes_every_id() {
    let mut sim = Sim::start();
    sim.run_until(300 * MS, rhythm(100, |_| 0));
    let before = sim.ports.modes.len();
    // Ten starts in one tick: the tick takes seven (each echoed), the next tick the other three.
    for id in 1..=10 {
        sim.ports.requests.push_back(request(ModeAction::Start, id));
    }
    sim.run_steady(310 * MS);
    let ids: Vec<u64> = sim.ports.modes[before..].iter().map(|m| m.request_id).collect();
    assert_eq!(ids, [1, 2, 3, 4, 5, 6, 7]);
    let tele = sim.ports.telemetry.last().unwrap();
    assert_eq!((tele.t_tick_ns, tele.tick, tele.t0_ns), (310 * MS, 1, 300 * MS), "one fresh controller");
    sim.run_steady(320 * MS);
    let ids: Vec<u64> = sim.ports.modes[before + 7..].iter().map(|m| m.request_id).collect();
    assert_eq!(ids, [8, 9, 10]);
    assert_eq!(sim.ports.modes.last().unwrap().requests, 10);
}

#[test]
fn a_pause_holds_against_a_teleop_that_keeps_publishing() {
    let mut sim = Sim::start_in(StartMode::Paused);
    sim.run_until(100 * MS, || None);
    // Teleop at 10 Hz, 0.1 m/s, from 105 ms to 1.505 s; a pause in the same tick as the 505 ms command.
    let mut t = 105 * MS;
    while t <= 1_505 * MS {
        sim.run_until(t, || None);
        if t == 505 * MS {
            sim.ports.requests.push_back(request(ModeAction::Pause, 3));
        }
        sim.ports.manual.push_back(manual(CommandSource::Ros2, 0.1, 0.0, t));
        t += 100 * MS;
    }
    assert_eq!(command_at(&sim, 410 * MS).linear_mps, 0.1, "driving before the pause");
    let m = mode_at(&sim, 510 * MS);
    assert_eq!((m.request_id, m.request_result, m.mode), (3, RequestResult::Accepted.code(), 1));
    // Silent from 1.51 s (the tick that took the last one): at 2.01 s the latch is over.
    sim.run_until(2_000 * MS, || None);
    for c in sim.ports.commands.iter().filter(|c| c.t_tick_ns >= 510 * MS) {
        assert!(c.is_zero_speed() && c.flags.contains(CommandFlags::STOPPED), "{c:?}");
    }
    assert_eq!(sim.node.mode().refusals().paused, 11, "505 ms .. 1.505 s, all refused");
    sim.ports.manual.push_back(manual(CommandSource::Ros2, 0.1, 0.0, 2_000 * MS));
    sim.run_until(2_010 * MS, || None);
    assert!(command_at(&sim, 2_000 * MS).is_zero_speed(), "2.0 s < 1.51 + 0.5 s: none sent yet");
    assert_eq!(command_at(&sim, 2_010 * MS).linear_mps, 0.1);
    assert_eq!(sim.ports.modes.last().unwrap().mode, OperatingMode::Manual.code());
}
