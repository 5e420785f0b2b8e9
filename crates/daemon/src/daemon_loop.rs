//! The daemon's per-tick work without the bus and without a clock: [`DaemonLoop::step`] keeps
//! every light sample and the newest wheel state received, runs the control tick on them, tracks
//! stale input, overruns and tick cost for telemetry and health. The loop
//! ([`crate::DaemonNode`], on the bus in [`crate::run()`]) calls it with what each tick received; tests and the simulator's
//! equivalence test call it with what they choose, at the times they choose.

use lightseek_bus::payload::{counters, fault};
use lightseek_bus::{
    CommandFlags, EscTelemetry, EstimateFlags, FleetPeer, GradientEstimate, Health, HealthState, LightSample,
    ProcessKind, TelemetryFlags, WheelCommand, WheelState,
};
use lightseek_control::{
    Control, ControlCounters, LightReading, Neighbour, TickOutput, ValidControllerConfig, WheelReading,
};

use crate::valid::ValidDaemonConfig;

/// Fleet reports one tick takes: the `fleet_peer` topic's whole subscriber buffer.
pub const PEER_BUFFER: usize = lightseek_bus::qos::FLEET_PEER.data.subscriber_buffer_size;

/// The daemon's state between ticks, bus and clock excluded: the entry point for running
/// exactly the daemon's per-tick code path without a bus and without real time.
///
/// ```
/// use lightseek_bus::{CommandFlags, LightSample};
/// use lightseek_daemon::{DaemonConfig, DaemonLoop};
///
/// let cfg = DaemonConfig { preset: Some("tb3".into()), ..Default::default() }.validate().unwrap();
/// let mut daemon = DaemonLoop::new(&cfg, 0);
/// let mut sample = LightSample::zeroed();
/// (sample.seq, sample.t_read_ns, sample.value) = (1, 5_000_000, 120.0);
/// // Each tick gets what the bus delivered since the last one (None: nothing new).
/// let out = daemon.step(10_000_000, &[sample], None);
/// assert!(!out.command.flags.contains(CommandFlags::STALE_INPUT));
/// // 100 ms later with nothing new, the kept sample is stale: the command is zero.
/// let out = daemon.step(110_000_000, &[], None);
/// assert!(out.command.is_zero_speed() && out.command.flags.contains(CommandFlags::STALE_INPUT));
/// ```
#[derive(Debug)]
pub struct DaemonLoop {
    /// The fleet link's reports for the next tick (`take_peers`), converted once.
    neighbours: [Neighbour; PEER_BUFFER],
    neighbours_kept: usize,
    control: Control,
    /// The controller's config, for a restart (start or resume).
    controller: ValidControllerConfig,
    /// Counters and filter resets of the controllers before the current one (restarts), so
    /// health's totals run from the daemon's start.
    past: ControlCounters,
    past_filter_resets: u64,
    /// Newest read time of any light sample handed in, for staleness while not seeking.
    newest_read_ns: Option<u64>,
    sample_timeout_ns: u64,
    /// Ticks that did not run the controller (paused, manual); health's `ticks` counts them too.
    idle_ticks: u64,
    wheels: Option<WheelState>,
    stale: bool,
    /// When the light publisher was reported gone (stopped, or found dead by a dead-node
    /// scan); cleared by a sample read after it.
    light_gone_at_ns: Option<u64>,
    /// Ticks zeroed because the light publisher was gone (the controller's stale ticks count
    /// the rest).
    gone_ticks: u64,
    overruns: u64,
    max_cost_ns: u64,
}

impl DaemonLoop {
    /// The controller of `cfg` (at the daemon's period, overrides applied), with `t0_ns` as
    /// t = 0 of its clock.
    pub fn new(cfg: &ValidDaemonConfig, t0_ns: u64) -> Self {
        DaemonLoop {
            neighbours: [Neighbour::default(); PEER_BUFFER],
            neighbours_kept: 0,
            control: Control::new(cfg.controller(), t0_ns),
            controller: cfg.controller().clone(),
            past: ControlCounters::default(),
            past_filter_resets: 0,
            newest_read_ns: None,
            sample_timeout_ns: cfg.controller().sample_timeout_ns(),
            idle_ticks: 0,
            wheels: None,
            stale: true,
            light_gone_at_ns: None,
            gone_ticks: 0,
            overruns: 0,
            max_cost_ns: 0,
        }
    }

    /// One tick at `now_ns`. `light` is every sample the bus delivered since the last tick
    /// (oldest first, empty when nothing came), `wheels` the newest wheel state (`None` when
    /// nothing new came): the loop keeps the newest wheel state and hands both to
    /// [`Control::tick`], which tells repeats by `seq`.
    ///
    /// The output's `command.t_ns` and the telemetry's timing fields are left for the caller
    /// to stamp when it publishes ([`DaemonLoop::account`]).
    pub fn step(&mut self, now_ns: u64, light: &[LightSample], wheels: Option<WheelState>) -> TickOutput {
        if wheels.is_some() {
            self.wheels = wheels;
        }
        self.see_light(light);
        // Converted as the tick reads them: no second buffer, nothing allocated.
        let readings = light.iter().map(LightReading::from);
        let neighbours = &self.neighbours[..self.neighbours_kept];
        let mut out = self.control.tick(now_ns, readings, self.wheels.as_ref().map(WheelReading::from), neighbours);
        self.neighbours_kept = 0;
        // What the tick was handed, for recordings and replay (docs/bus.md, EscTelemetry).
        out.telemetry.set_tick_inputs(now_ns, self.control.t0_ns(), light, self.wheels.as_ref());
        let gone = self.light_gone_at_ns.is_some();
        if gone {
            // Flagged so a replay re-applies the zeroing (the event is not in the tick's inputs).
            out.telemetry.flags.insert(TelemetryFlags::LIGHT_GONE);
        }
        if gone && !out.command.flags.contains(CommandFlags::STALE_INPUT) {
            // The producer is gone: zero now rather than at the controller's sample timeout.
            let mut zero = WheelCommand::zeroed();
            (zero.t_tick_ns, zero.t_sample_ns) = (out.command.t_tick_ns, out.command.t_sample_ns);
            zero.flags.insert(CommandFlags::STALE_INPUT);
            out.command = zero;
            out.telemetry.flags.insert(TelemetryFlags::STALE_INPUT);
            self.gone_ticks += 1;
        }
        let stale = gone || self.control.is_stale();
        out.stale_changed = (stale != self.stale).then_some(stale);
        self.stale = stale;
        out
    }

    /// The fleet link's reports that arrived since the last tick (oldest first, at most
    /// [`PEER_BUFFER`]: the newest are kept), for the next [`DaemonLoop::step`]; a tick that
    /// does not run the controller drops them (the controller keeps its own table).
    pub fn take_peers(&mut self, peers: &[FleetPeer]) {
        let peers = &peers[peers.len().saturating_sub(PEER_BUFFER)..];
        for (slot, p) in self.neighbours.iter_mut().zip(peers) {
            *slot = Neighbour::from(p);
        }
        self.neighbours_kept = peers.len();
    }

    /// The controller's estimate record after the last tick, for `<prefix>/estimate`
    /// (`seq` and `t_ns` are the publisher's to set).
    pub fn estimate(&self) -> GradientEstimate {
        let s = self.control.shared_estimate();
        let mut e = GradientEstimate::zeroed();
        e.t0_ns = self.control.t0_ns();
        if let Some([x, y]) = s.point {
            (e.x_m, e.y_m) = (x, y);
        }
        e.theta_rad = s.theta_rad;
        if let Some((value, t_read_ns)) = s.newest {
            (e.value_raw, e.t_sample_ns) = (value, t_read_ns);
        }
        e.f = s.f;
        (e.grad_x, e.grad_y) = (s.grad[0], s.grad[1]);
        (e.p_xx, e.p_xy, e.p_yy) = (s.cov[0][0], s.cov[0][1], s.cov[1][1]);
        if s.valid && s.point.is_some() {
            e.flags.insert(EstimateFlags::VALID);
        }
        if s.found {
            e.flags.insert(EstimateFlags::SOURCE_FOUND);
        }
        if s.stale || self.stale {
            e.flags.insert(EstimateFlags::STALE_INPUT);
        }
        e
    }

    /// A tick at `now_ns` while the controller does not run (paused, manual): keeps the newest
    /// wheel state and the light input's freshness (no sample for the controller's sample
    /// timeout, or the publisher gone, is stale) for health. Returns the staleness change.
    pub fn idle(&mut self, now_ns: u64, light: &[LightSample], wheels: Option<WheelState>) -> Option<bool> {
        self.idle_ticks += 1;
        self.neighbours_kept = 0;
        if wheels.is_some() {
            self.wheels = wheels;
        }
        self.see_light(light);
        let stale = self.light_gone_at_ns.is_some()
            || self.newest_read_ns.is_none_or(|t| now_ns.saturating_sub(t) > self.sample_timeout_ns);
        let changed = (stale != self.stale).then_some(stale);
        self.stale = stale;
        changed
    }

    /// A fresh controller with `t0_ns` as t = 0 (start, resume): it begins like the daemon's
    /// first, with the newest wheel state; health's counters go on from the old one's.
    pub fn restart(&mut self, t0_ns: u64) {
        let c = self.control.counters();
        self.past.ticks += c.ticks;
        self.past.stale_ticks += c.stale_ticks;
        self.past.samples_received += c.samples_received;
        self.past.gekf_updates += c.gekf_updates;
        self.past_filter_resets += self.control.esc().counters().filter_resets;
        self.control = Control::new(&self.controller, t0_ns);
    }

    fn see_light(&mut self, light: &[LightSample]) {
        if let Some(newest) = light.iter().map(|s| s.t_read_ns).max() {
            self.newest_read_ns = Some(self.newest_read_ns.map_or(newest, |t| t.max(newest)));
        }
        if self.light_gone_at_ns.is_some_and(|at| light.iter().any(|s| s.t_read_ns > at)) {
            self.light_gone_at_ns = None;
        }
    }

    /// The light publisher left or was found dead at `now_ns` (its event on the light topic):
    /// every tick commands zero, flagged STALE_INPUT, until a sample read after `now_ns`
    /// arrives, instead of waiting for the controller's sample timeout.
    pub fn light_gone(&mut self, now_ns: u64) {
        self.light_gone_at_ns = Some(now_ns);
    }

    /// Records a tick's timing into its telemetry: the overruns so far (`overruns`, from the
    /// schedule), the tick's cost, and the OVERRUN flag when this tick missed periods.
    pub fn account(&mut self, telemetry: &mut EscTelemetry, overruns: u64, missed: u64, cost_ns: u64) {
        self.overruns = overruns;
        self.max_cost_ns = self.max_cost_ns.max(cost_ns);
        telemetry.overruns = overruns;
        telemetry.tick_cost_ns = cost_ns;
        if missed > 0 {
            telemetry.flags.insert(TelemetryFlags::OVERRUN);
        }
    }

    /// True while the light input is stale (no sample yet, too old, or frozen).
    pub fn is_stale(&self) -> bool {
        self.stale
    }

    /// The control tick's state.
    pub fn control(&self) -> &Control {
        &self.control
    }

    /// The newest wheel state received (what the next tick uses if nothing newer comes).
    pub fn wheels(&self) -> Option<&WheelState> {
        self.wheels.as_ref()
    }

    /// Largest tick cost seen.
    pub fn max_cost_ns(&self) -> u64 {
        self.max_cost_ns
    }

    /// The health sample for `now_ns`; `commands` is how many commands were published.
    pub fn health(&self, commands: u64, now_ns: u64) -> Health {
        let c = self.control.counters();
        let state = if self.stale { HealthState::Degraded } else { HealthState::Running };
        let mut h = Health::new(ProcessKind::Daemon, state);
        h.t_ns = now_ns;
        h.fault = if self.stale { fault::INPUT_STALE } else { fault::NONE };
        use counters::daemon as d;
        let p = self.past;
        h.counters[d::TICKS] = p.ticks + c.ticks + self.idle_ticks;
        h.counters[d::OVERRUNS] = self.overruns;
        h.counters[d::GEKF_UPDATES] = p.gekf_updates + c.gekf_updates;
        h.counters[d::STALE_TICKS] = p.stale_ticks + c.stale_ticks + self.gone_ticks;
        h.counters[d::FILTER_RESETS] = self.past_filter_resets + self.control.esc().counters().filter_resets;
        h.counters[d::COMMANDS_PUBLISHED] = commands;
        h.counters[d::SAMPLES_RECEIVED] = p.samples_received + c.samples_received;
        h.counters[d::MAX_TICK_COST_NS] = self.max_cost_ns;
        h
    }
}
