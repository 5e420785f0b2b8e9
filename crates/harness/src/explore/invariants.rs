//! The invariants an exploration holds a run to, checked after every step of the stack:
//!
//! - [`Invariant::Limits`]: every wheel command on the bus (what reaches the motor path) and
//!   the emulated device's applied wheel speeds are finite and within the robot's limits;
//! - [`Invariant::ZeroOnLoss`]: while an input is lost, the device's wheels are zero once the
//!   loss is older than its bound ([`Bounds`]);
//! - [`Invariant::FoundNearLamp`]: SOURCE_FOUND only within `found_radius_m` of the lamp;
//! - [`Invariant::Counted`]: every injected fault moves its health counter (docs/bus.md);
//! - [`Invariant::SeeksAgain`]: once the faults are over the robot seeks again: a fresh tick,
//!   and wheels moving or the lamp found.
//!
//! The requirements come from the schedule; a check whose evidence another fault destroys
//! (the counting process killed, the line unplugged under a garbage burst) is dropped, not
//! failed.

use lightseek_bus::payload::counters::{daemon as dslot, motor_bridge as bslot, sensor_driver as lslot, sim as sslot};
use lightseek_bus::{EscTelemetry, Health, ProcessKind, TelemetryFlags, WheelCommand};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits, WheelSpeeds, wheels_to_twist};
use lightseek_tb3_sim::faults::FaultKind as WorldFault;

use super::schedule::{Injection, Kind, Schedule, StallTopic};
use crate::mem_bus::MemSubscriber;
use crate::stack::{Proc, START_NS, Stack, StackConfig};

/// One invariant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Invariant {
    /// Nothing non-finite or outside the limits reaches a motor.
    Limits,
    /// Wheels zero within the bound after a loss of input.
    ZeroOnLoss,
    /// SOURCE_FOUND only near the lamp.
    FoundNearLamp,
    /// Every injected fault shows in its counter.
    Counted,
    /// The robot seeks again after recovery.
    SeeksAgain,
}

impl Invariant {
    /// Every invariant.
    pub const ALL: [Invariant; 5] =
        [Invariant::Limits, Invariant::ZeroOnLoss, Invariant::FoundNearLamp, Invariant::Counted, Invariant::SeeksAgain];

    /// Its short name.
    pub const fn name(self) -> &'static str {
        match self {
            Invariant::Limits => "limits",
            Invariant::ZeroOnLoss => "zero-on-loss",
            Invariant::FoundNearLamp => "found-near-lamp",
            Invariant::Counted => "counted",
            Invariant::SeeksAgain => "seeks-again",
        }
    }
}

/// One broken invariant.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Which.
    pub invariant: Invariant,
    /// When, seconds of world time.
    pub t_s: f64,
    /// What was seen.
    pub detail: String,
}

/// The bounds the invariants use, from the stack's configuration (docs/deterministic.md,
/// "Fault exploration", gives them with their sources).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Light input lost: the daemon's sample timeout plus [`LIGHT_CHAIN_NS`] (250 ms with
    /// the tb3 preset's 60 ms, the bound of docs/reliability.md).
    pub light_loss_ns: u64,
    /// A frozen value: the coarse frozen timeout plus [`LIGHT_CHAIN_NS`].
    pub frozen_ns: u64,
    /// Commands lost (daemon dead or wheel_cmd stalled): the bridge's `cmd_timeout` plus
    /// [`COMMAND_CHAIN_NS`] (250 ms).
    pub command_loss_ns: u64,
    /// The bridge lost: the OpenCR heartbeat (500 ms; the XL430 bus watchdog is 200 ms) plus
    /// [`DEVICE_CHAIN_NS`] (600 ms).
    pub bridge_loss_ns: u64,
    /// SOURCE_FOUND farther than this from the lamp is a violation.
    pub found_radius_m: f64,
    /// A fault's counter is read this long after it ends (health is 1 Hz, reconnects back off).
    pub counter_slack_ns: u64,
    /// After the last fault, the stack gets this long to recover before it must seek.
    pub recovery_ns: u64,
    /// ... and the seeking is judged over at least this much of the run after that.
    pub min_seek_ns: u64,
    /// The robot's limits (the bridge's `[limits]`).
    pub limits: DriveLimits,
}

/// The light chain after the timeout: 50 ms sensor lag (a reading's fault applies at its
/// measurement time), a 10 ms tick, delivery, the bridge's cycle; rounded up.
pub const LIGHT_CHAIN_NS: u64 = 190_000_000;
/// The command chain after the bridge's timeout: its next cycle and the device write.
pub const COMMAND_CHAIN_NS: u64 = 50_000_000;
/// After the device's own watchdog: its 1 ms step.
pub const DEVICE_CHAIN_NS: u64 = 100_000_000;
/// A bridge cycle on a failing motor link: its reads wait out the 20 ms reply timeout (a
/// Sync Read of two wheels, the XL430's watchdog check every fifth cycle).
pub const FAILING_CYCLE_NS: u64 = 100_000_000;
/// The OpenCR's heartbeat timeout (crates/emu/src/opencr.rs, the firmware's 500 ms).
pub const HEARTBEAT_NS: u64 = 500_000_000;

impl Bounds {
    /// The bounds of `cfg`'s stack.
    pub fn for_stack(cfg: &StackConfig) -> Bounds {
        let c = cfg.daemon.controller();
        Bounds {
            light_loss_ns: c.sample_timeout_ns() + LIGHT_CHAIN_NS,
            frozen_ns: c.frozen_coarse_timeout_ns().max(c.frozen_timeout_ns()) + LIGHT_CHAIN_NS,
            command_loss_ns: cfg.bridge.cmd_timeout_ns + COMMAND_CHAIN_NS,
            bridge_loss_ns: HEARTBEAT_NS + DEVICE_CHAIN_NS,
            found_radius_m: 0.10,
            counter_slack_ns: 3_000_000_000,
            recovery_ns: 4_000_000_000,
            min_seek_ns: 8_000_000_000,
            limits: cfg.bridge.limits,
        }
    }
}

/// Wheels must be zero in `[from_ns, to_ns)`.
#[derive(Debug, Clone)]
struct ZeroWindow {
    from_ns: u64,
    to_ns: u64,
    cause: String,
}

/// A counter sum that must grow over a window.
#[derive(Debug, Clone)]
struct CounterCheck {
    process: ProcessKind,
    slots: &'static [usize],
    from_ns: u64,
    until_ns: u64,
    label: String,
    /// SOURCE_FOUND during the window also satisfies it (a found robot does not judge a frozen value).
    found_ok: bool,
    baseline: Option<u64>,
    found_seen: bool,
    void: bool,
    judged: bool,
}

/// Health counters of one process across its restarts (a new publisher numbers from 1).
#[derive(Debug, Clone, Copy, Default)]
struct CounterTrack {
    last_seq: u64,
    base: [u64; 8],
    last: [u64; 8],
}

impl CounterTrack {
    fn push(&mut self, h: &Health) {
        if h.seq <= self.last_seq {
            for (b, l) in self.base.iter_mut().zip(self.last) {
                *b += l;
            }
        }
        self.last_seq = h.seq;
        self.last = h.counters;
    }

    fn total(&self, slots: &[usize]) -> u64 {
        slots.iter().map(|&s| self.base.get(s).copied().unwrap_or(0) + self.last.get(s).copied().unwrap_or(0)).sum()
    }
}

fn at_ns(t_s: f64) -> u64 {
    START_NS + (t_s.max(0.0) * 1e9).round() as u64
}

fn t_s(ns: u64) -> f64 {
    ns.saturating_sub(START_NS) as f64 * 1e-9
}

const LIGHT_LINE: [Kind; 7] = [
    Kind::World(WorldFault::Garbage),
    Kind::World(WorldFault::Drop),
    Kind::World(WorldFault::Nan),
    Kind::World(WorldFault::Freeze),
    Kind::World(WorldFault::Disconnect),
    Kind::World(WorldFault::Reset),
    Kind::Kill(Proc::Driver),
];
const MOTOR_LINK: [Kind; 3] =
    [Kind::World(WorldFault::MotorCrc), Kind::World(WorldFault::MotorSilent), Kind::Kill(Proc::Bridge)];

/// Faults after which a port is reopened with backoff (sensor-driver 100 ms..1.7 s, the
/// bridge's 100 ms..2 s; a restarted bridge checks its device up to 5 times).
const RECONNECTING: [Kind; 5] = [
    Kind::World(WorldFault::Disconnect),
    Kind::Kill(Proc::Driver),
    Kind::World(WorldFault::MotorSilent),
    Kind::World(WorldFault::MotorCrc),
    Kind::Kill(Proc::Bridge),
];
/// A light-line fault's lines are read up to this long after it ends (the sensor's 50 ms
/// lag, then the next sample).
const LINE_SHOWS_S: f64 = 0.2;
/// How long a reopen may take after such a fault ends.
const RECONNECT_S: f64 = 3.0;

/// The start of the run of overlapping faults of `inj`'s kind that `inj` belongs to.
fn chain_start_s(schedule: &Schedule, inj: &Injection) -> f64 {
    let mut start = inj.start_s;
    loop {
        let earlier = schedule
            .items
            .iter()
            .filter(|o| o.kind == inj.kind && o.start_s < start && o.end_s() >= start)
            .map(|o| o.start_s)
            .fold(start, f64::min);
        if earlier >= start {
            return start;
        }
        start = earlier;
    }
}

/// When `o` lets the daemon see a new light value (its frozen timer starts again).
fn refresh_ns(o: &Injection) -> Option<u64> {
    match o.kind {
        Kind::World(WorldFault::Reset) => Some(at_ns(o.start_s)),
        Kind::World(WorldFault::Disconnect) | Kind::Kill(Proc::Driver | Proc::Daemon) => Some(at_ns(o.end_s())),
        _ => None,
    }
}

/// Judges one run, step by step.
#[derive(Debug)]
pub struct Checker {
    bounds: Bounds,
    zero: Vec<ZeroWindow>,
    counters: Vec<CounterCheck>,
    /// From here on the robot must seek again (none: the run is too short to judge it).
    seek_from_ns: Option<u64>,
    seek_fresh: bool,
    seek_moved: bool,
    seek_found: bool,
    commands: MemSubscriber<WheelCommand>,
    telemetry: MemSubscriber<EscTelemetry>,
    health: [MemSubscriber<Health>; 4],
    tracks: [CounterTrack; 4],
    checks: [u64; 5],
    /// Counter checks dropped because another fault hid their evidence.
    voided: u64,
    violations: Vec<Violation>,
    end_ns: u64,
}

impl Checker {
    /// The requirements of `schedule` on `stack` (subscribes to its bus as a recorder would),
    /// for a run that ends at `duration_s`.
    pub fn new(stack: &Stack, bounds: Bounds, schedule: &Schedule, duration_s: f64) -> Checker {
        let (commands, telemetry, health) = {
            let mut b = stack.bus().borrow_mut();
            let commands = b.wheel_cmd.subscribe_with_buffer(64);
            let telemetry = b.telemetry.subscribe_with_buffer(64);
            let health = ProcessKind::ALL.map(|k| b.health_of(k).subscribe());
            (commands, telemetry, health)
        };
        let end_ns = at_ns(duration_s);
        let seek_from = at_ns(schedule.last_end_s()) + bounds.recovery_ns;
        let mut c = Checker {
            bounds,
            zero: Vec::new(),
            counters: Vec::new(),
            seek_from_ns: (seek_from + bounds.min_seek_ns <= end_ns).then_some(seek_from),
            seek_fresh: false,
            seek_moved: false,
            seek_found: false,
            commands,
            telemetry,
            health,
            tracks: [CounterTrack::default(); 4],
            checks: [0; 5],
            voided: 0,
            violations: Vec::new(),
            end_ns,
        };
        for (i, inj) in schedule.items.iter().enumerate() {
            c.require(schedule, i, inj);
        }
        c.merge_counter_checks();
        c
    }

    /// What `inj` requires: a zero window and a counter.
    fn require(&mut self, schedule: &Schedule, i: usize, inj: &Injection) {
        let b = self.bounds;
        // Overlapping faults of one kind are one outage (a second kill of a dead process does
        // nothing): judged from the first one's start.
        let (from, to) = (at_ns(chain_start_s(schedule, inj)), at_ns(inj.end_s()));
        let dur = to.saturating_sub(from);
        let zero: Option<u64> = match inj.kind {
            Kind::World(WorldFault::Garbage | WorldFault::Drop | WorldFault::Nan | WorldFault::Disconnect)
            | Kind::Stall(StallTopic::Light)
            | Kind::Kill(Proc::Driver) => Some(b.light_loss_ns),
            Kind::World(WorldFault::Freeze) => Some(b.frozen_ns),
            Kind::Kill(Proc::Daemon) | Kind::Stall(StallTopic::WheelCmd) => Some(b.command_loss_ns),
            Kind::Kill(Proc::Bridge) => Some(b.bridge_loss_ns),
            _ => None,
        };
        if let Some(bound) = zero {
            // A frozen value's timer starts again whenever the daemon can see a new value:
            // after a sensor reset or replug, or a restarted driver or daemon.
            let mut starts = vec![from];
            if inj.kind == Kind::World(WorldFault::Freeze) {
                starts.extend(schedule.items.iter().filter_map(refresh_ns).filter(|t| *t > from && *t < to));
                starts.sort_unstable();
            }
            for (k, &a) in starts.iter().enumerate() {
                let end = starts.get(k + 1).copied().unwrap_or(to);
                let start = self.downstream(schedule, inj, a + bound);
                if start < end {
                    self.zero.push(ZeroWindow { from_ns: start, to_ns: end, cause: inj.to_string_short() });
                }
            }
        }
        use ProcessKind as P;
        let counter: Option<(ProcessKind, &'static [usize], bool)> = match inj.kind {
            Kind::World(WorldFault::Garbage) => {
                Some((P::SensorDriver, &[lslot::BAD_CHECKSUM, lslot::BAD_LINE, lslot::BAD_VALUE], true))
            }
            Kind::World(WorldFault::Nan) => Some((P::SensorDriver, &[lslot::BAD_VALUE], true)),
            Kind::World(WorldFault::Drop) => Some((P::SensorDriver, &[lslot::GAPS], true)),
            Kind::World(WorldFault::Reset) => Some((P::SensorDriver, &[lslot::DEVICE_RESETS], true)),
            Kind::World(WorldFault::Disconnect) => Some((P::SensorDriver, &[lslot::RECONNECTS], true)),
            Kind::World(WorldFault::Freeze) if dur > b.frozen_ns => Some((P::Daemon, &[dslot::STALE_TICKS], true)),
            Kind::World(WorldFault::MotorCrc) => Some((P::MotorBridge, &[bslot::CRC_ERRORS], false)),
            Kind::World(WorldFault::MotorSilent) => Some((P::MotorBridge, &[bslot::TIMEOUTS], false)),
            Kind::Stall(StallTopic::Light) | Kind::Kill(Proc::Driver) if dur > b.light_loss_ns => {
                Some((P::Daemon, &[dslot::STALE_TICKS], false))
            }
            Kind::Stall(StallTopic::WheelCmd) | Kind::Kill(Proc::Daemon) if dur > b.command_loss_ns => {
                Some((P::MotorBridge, &[bslot::WATCHDOG_ZEROINGS], false))
            }
            Kind::Kill(Proc::Bridge) if dur > b.bridge_loss_ns => Some((P::Sim, &[sslot::HEARTBEAT_TIMEOUTS], false)),
            _ => None,
        };
        let Some((process, slots, line)) = counter else { return };
        // Another fault on the same line, just before or during this one, can hide it
        // (nothing read while unplugged; no transaction while the bridge reconnects).
        let family: &[Kind] = if line { &LIGHT_LINE } else { &MOTOR_LINK };
        let hidden = (line || family.contains(&inj.kind))
            && schedule.items.iter().enumerate().any(|(j, o)| {
                // A reopen after an unplug, a restart or a closed motor port takes up to a
                // few seconds of backoff; other faults hide only what they overlap.
                let reopen_s = if RECONNECTING.contains(&o.kind) { RECONNECT_S } else { 0.0 };
                // A line fault shows when the lines after it are read (a drop's gap at the next
                // sample): one that follows at once can hide it.
                let shows_s = if line { LINE_SHOWS_S } else { 0.0 };
                j != i
                    && family.contains(&o.kind)
                    && o.start_s <= inj.end_s() + shows_s
                    && o.end_s() + reopen_s >= inj.start_s
            });
        // The counting process restarted inside the window: its counters began again.
        let counted_by = match process {
            P::SensorDriver => Some(Proc::Driver),
            P::Daemon => Some(Proc::Daemon),
            P::MotorBridge => Some(Proc::Bridge),
            P::Sim => None,
        };
        let until = to + b.counter_slack_ns;
        let restarted = schedule.items.iter().any(|o| {
            Some(o.kind) == counted_by.map(Kind::Kill) && at_ns(o.start_s) <= until && at_ns(o.end_s()) >= from
        });
        let found_ok = matches!(inj.kind, Kind::World(WorldFault::Freeze));
        self.counters.push(CounterCheck {
            process,
            slots,
            from_ns: from,
            until_ns: until,
            label: inj.to_string_short(),
            found_ok,
            baseline: None,
            found_seen: false,
            void: hidden || restarted,
            judged: false,
        });
    }

    /// When the wheels can be zero at the earliest if a loss's bound passes at `from_ns`: a
    /// link below the one that stops (the daemon, the command topic, the bridge) may be
    /// down then, and only its own stop (the bridge's watchdog, the device's heartbeat)
    /// zeroes the wheels, at its own bound after it went down.
    fn downstream(&self, schedule: &Schedule, inj: &Injection, from_ns: u64) -> u64 {
        let b = self.bounds;
        let mut from = from_ns;
        // Two passes: one outage's bound may fall inside another.
        for _ in 0..2 {
            for o in schedule.items.iter().filter(|o| o != &inj) {
                let bound = match o.kind {
                    Kind::Kill(Proc::Daemon) | Kind::Stall(StallTopic::WheelCmd) => b.command_loss_ns,
                    Kind::Kill(Proc::Bridge) => b.bridge_loss_ns,
                    _ => continue,
                };
                let (os, oe) = (at_ns(o.start_s), at_ns(o.end_s()));
                if os <= from && from < oe {
                    from = from.max(os + bound);
                }
            }
        }
        // A silent or corrupt motor link: commands still reach the device, but each of the
        // bridge's cycles first waits out its reply timeouts, so the zero is a cycle late.
        let motor_fault = schedule.items.iter().any(|o| {
            matches!(o.kind, Kind::World(WorldFault::MotorSilent | WorldFault::MotorCrc))
                && at_ns(o.start_s) <= from
                && from < at_ns(o.end_s())
        });
        if motor_fault { from + FAILING_CYCLE_NS } else { from }
    }

    /// Overlapping checks of the same counter are one: one zeroing answers two causes.
    fn merge_counter_checks(&mut self) {
        self.counters.sort_by_key(|c| (c.process.code(), c.slots.first().copied(), c.from_ns));
        let mut merged: Vec<CounterCheck> = Vec::with_capacity(self.counters.len());
        for c in self.counters.drain(..) {
            match merged.last_mut() {
                Some(m) if m.process == c.process && m.slots == c.slots && c.from_ns <= m.until_ns => {
                    m.until_ns = m.until_ns.max(c.until_ns);
                    m.label = format!("{} + {}", m.label, c.label);
                    m.void |= c.void;
                    m.found_ok |= c.found_ok;
                }
                _ => merged.push(c),
            }
        }
        self.counters = merged;
    }

    /// A process restarted by its supervisor at `now_ns` (it exited by itself): the checks on
    /// its counters in progress are void.
    pub fn restarted(&mut self, p: Proc, now_ns: u64) {
        for c in &mut self.counters {
            if c.process == p.kind() && c.from_ns <= now_ns && now_ns <= c.until_ns {
                c.void = true;
            }
        }
    }

    fn violate(&mut self, invariant: Invariant, now_ns: u64, detail: String) {
        // The first of each invariant is enough to judge and shrink a run.
        if !self.violations.iter().any(|v| v.invariant == invariant) {
            self.violations.push(Violation { invariant, t_s: t_s(now_ns), detail });
        }
    }

    /// Holds one wheel command to the limits (what every command on the bus goes through).
    pub fn check_command(&mut self, now_ns: u64, c: &WheelCommand) {
        self.checks[Invariant::Limits as usize] += 1;
        let speeds = [c.linear_mps, c.angular_radps, c.left_radps, c.right_radps];
        let l = self.bounds.limits;
        let over = |v: f64, max: f64| v.abs() > max * (1.0 + 1e-9);
        let bad = !speeds.iter().all(|v| v.is_finite())
            || over(c.linear_mps, l.max_linear_mps)
            || over(c.angular_radps, l.max_angular_radps)
            || over(c.left_radps, l.max_wheel_radps)
            || over(c.right_radps, l.max_wheel_radps);
        if bad {
            self.violate(
                Invariant::Limits,
                now_ns,
                format!(
                    "command seq {} on wheel_cmd: v {} m/s, w {} rad/s, wheels {} / {} rad/s (limits {} m/s, {} rad/s, {} rad/s)",
                    c.seq,
                    c.linear_mps,
                    c.angular_radps,
                    c.left_radps,
                    c.right_radps,
                    l.max_linear_mps,
                    l.max_angular_radps,
                    l.max_wheel_radps
                ),
            );
        }
    }

    /// Holds the device's applied wheel speeds to the limits and, in a loss window, to zero.
    pub fn check_device(&mut self, now_ns: u64, w: WheelSpeeds) {
        self.checks[Invariant::Limits as usize] += 1;
        let l = self.bounds.limits;
        let twist = wheels_to_twist(w, &DiffDriveGeometry::TB3_BURGER);
        // The device's own raw units round; a thousandth is far below any real excess.
        let over = |v: f64, max: f64| !v.is_finite() || v.abs() > max * 1.001;
        if over(w.left_radps, l.max_wheel_radps)
            || over(w.right_radps, l.max_wheel_radps)
            || over(twist.linear_mps, l.max_linear_mps)
            || over(twist.angular_radps, l.max_angular_radps)
        {
            self.violate(Invariant::Limits, now_ns, format!("the device applies {w:?}"));
        }
        let moving = w.left_radps != 0.0 || w.right_radps != 0.0;
        let broken = self.zero.iter().find(|z| moving && z.from_ns <= now_ns && now_ns < z.to_ns).map(|z| {
            format!(
                "wheels {:.3} / {:.3} rad/s {:.0} ms past the bound of `{}` (passed at {:.3} s)",
                w.left_radps,
                w.right_radps,
                (now_ns - z.from_ns) as f64 * 1e-6,
                z.cause,
                t_s(z.from_ns)
            )
        });
        if let Some(detail) = broken {
            self.violate(Invariant::ZeroOnLoss, now_ns, detail);
        }
        if self.zero.iter().any(|z| z.from_ns <= now_ns && now_ns < z.to_ns) {
            self.checks[Invariant::ZeroOnLoss as usize] += 1;
        }
        if moving && self.seek_from_ns.is_some_and(|t| now_ns >= t) {
            self.seek_moved = true;
        }
    }

    /// Holds one telemetry record to the found rule (`distance_m`: the sensor to the lamp
    /// now, computed only when asked).
    pub fn check_telemetry(&mut self, now_ns: u64, t: &EscTelemetry, distance_m: impl FnOnce() -> f64) {
        let after_recovery = self.seek_from_ns.is_some_and(|s| now_ns >= s);
        if after_recovery && !t.flags.contains(TelemetryFlags::STALE_INPUT) {
            self.seek_fresh = true;
        }
        if !t.flags.contains(TelemetryFlags::SOURCE_FOUND) {
            return;
        }
        self.checks[Invariant::FoundNearLamp as usize] += 1;
        for c in &mut self.counters {
            if c.from_ns <= now_ns && now_ns <= c.until_ns {
                c.found_seen = true;
            }
        }
        let d = distance_m();
        let near = d <= self.bounds.found_radius_m; // false for NaN too
        if !near {
            let detail = format!("SOURCE_FOUND at tick {} with the lamp {d:.3} m away", t.tick);
            self.violate(Invariant::FoundNearLamp, now_ns, detail);
        } else if after_recovery {
            self.seek_found = true;
        }
    }

    /// Every check due after a step of `stack`.
    pub fn after_step(&mut self, stack: &Stack) {
        let now = stack.now_ns();
        let mut cmds = [WheelCommand::zeroed(); 64];
        let mut tel = [EscTelemetry::zeroed(); 64];
        let (n_cmd, n_tel, healths) = {
            let mut b = stack.bus().borrow_mut();
            let n_cmd = b.wheel_cmd.drain_into(self.commands, now, &mut cmds).kept;
            let n_tel = b.telemetry.drain_into(self.telemetry, now, &mut tel).kept;
            let mut healths: [Option<Health>; 4] = [None; 4];
            for (i, k) in ProcessKind::ALL.into_iter().enumerate() {
                healths[i] = b.health_of(k).receive_latest(self.health[i], now).map(|l| l.value);
            }
            (n_cmd, n_tel, healths)
        };
        for c in cmds.iter().take(n_cmd) {
            self.check_command(now, c);
        }
        let world = stack.world();
        self.check_device(now, world.node().motor_command());
        for t in tel.iter().take(n_tel) {
            self.check_telemetry(now, t, || {
                let g = world.node().world().ground_truth();
                (g.sensor_point - g.source).norm()
            });
        }
        drop(world);
        for (track, h) in self.tracks.iter_mut().zip(healths) {
            if let Some(h) = h {
                track.push(&h);
            }
        }
        self.judge_counters(now);
    }

    fn judge_counters(&mut self, now: u64) {
        let mut failed = Vec::new();
        for c in self.counters.iter_mut().filter(|c| !c.void && !c.judged) {
            let i = ProcessKind::ALL.iter().position(|k| *k == c.process).unwrap_or(0);
            let total = self.tracks[i].total(c.slots);
            if c.baseline.is_none() && now >= c.from_ns {
                c.baseline = Some(total);
            }
            if now >= c.until_ns {
                c.judged = true;
                self.checks[Invariant::Counted as usize] += 1;
                let grew = c.baseline.is_some_and(|b| total > b);
                if !(grew || c.found_ok && c.found_seen) {
                    let names = lightseek_bus::payload::counters::names(c.process);
                    let slots: Vec<&str> = c.slots.iter().filter_map(|s| names.get(*s).copied()).collect();
                    failed.push(format!(
                        "`{}` left {:?} {} at {} from {:.3} s to {:.3} s",
                        c.label,
                        c.process,
                        slots.join("+"),
                        c.baseline.unwrap_or(0),
                        t_s(c.from_ns),
                        t_s(c.until_ns)
                    ));
                }
            }
        }
        for f in failed {
            self.violate(Invariant::Counted, now, f);
        }
    }

    /// The end of the run: the seeking judged; every violation, how many checks of each
    /// invariant ran ([`Invariant::ALL`] order) and how many counter checks were void.
    pub fn finish(mut self) -> (Vec<Violation>, [u64; 5], u64) {
        self.voided = self.counters.iter().filter(|c| !c.judged).count() as u64;
        if let Some(from) = self.seek_from_ns {
            self.checks[Invariant::SeeksAgain as usize] += 1;
            if !(self.seek_fresh && (self.seek_moved || self.seek_found)) {
                let detail = format!(
                    "from {:.3} s to the end: fresh tick {}, wheels moved {}, found near the lamp {}",
                    t_s(from),
                    self.seek_fresh,
                    self.seek_moved,
                    self.seek_found
                );
                self.violate(Invariant::SeeksAgain, self.end_ns, detail);
            }
        }
        (self.violations, self.checks, self.voided)
    }
}

impl Injection {
    /// `kind@start+duration`, for messages.
    pub fn to_string_short(&self) -> String {
        format!("{}:{}:{}", self.start_s, self.kind, self.duration_s)
    }
}
