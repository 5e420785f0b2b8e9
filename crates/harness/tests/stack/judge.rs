//! A run of the whole stack as the tests judge it: what a recorder on the bus would keep (every
//! ground-truth row, wheel command and telemetry record, the newest Health of each process),
//! with the stack at hand to kill, restart and fault it between two calls of [`Run::until`].

use lightseek_bus::payload::GroundTruth;
use lightseek_bus::{
    CommandSource, EscTelemetry, Health, ManualCommand, ModeAction, ModeRequest, ModeState, TelemetryFlags, Topic,
    WheelCommand,
};
use lightseek_daemon::StartMode;
use lightseek_harness::mem_bus::{MemSubscriber, MemTopic};
use lightseek_harness::mission::{MissionOptions, prepared, stack_config};
use lightseek_harness::stack::{LatencyKind, Proc, START_NS, Stack};
use lightseek_sim::{Preset, RunOptions};
use lightseek_tb3::MotorKind;
use lightseek_tb3_sim::faults::FaultPlan;

/// The publisher id of the test's teleop ([`Run::manual`]); another sender uses another.
pub(crate) const TELEOP: u128 = 0x7e1e;

/// What a run is made of.
#[derive(Debug, Clone)]
pub(crate) struct Setup {
    /// The preset (`tb3`, `tb3-moving`).
    pub preset: &'static str,
    /// The motor device.
    pub motor: MotorKind,
    /// The world's seed (sensor noise).
    pub seed: u64,
    /// The stack's seed (every latency draw).
    pub stack_seed: u64,
    /// The robot's start heading.
    pub heading_rad: f64,
    /// How long the world runs.
    pub duration_s: f64,
    /// tb3-sim's `--faults` SPEC.
    pub faults: &'static str,
    /// The daemon's start mode (the missions seek from the start).
    pub start_mode: StartMode,
}

impl Setup {
    /// The tb3 preset through the OpenCR for `duration_s`, seeds 1, start heading 0.7 rad (the
    /// real-time loopback tests' start).
    pub(crate) fn tb3(duration_s: f64) -> Self {
        Setup {
            preset: "tb3",
            motor: MotorKind::Opencr,
            seed: 1,
            stack_seed: 1,
            heading_rad: 0.7,
            duration_s,
            faults: "",
            start_mode: StartMode::Seeking,
        }
    }
}

/// A stack and what its bus carried so far.
pub(crate) struct Run {
    /// The stack (kill, restart, look at a node).
    pub stack: Stack,
    /// Every ground-truth row (100 Hz: what the motor device was commanded, where the robot is).
    pub truth: Vec<GroundTruth>,
    /// Every wheel command the daemon published.
    pub commands: Vec<WheelCommand>,
    /// Every telemetry record.
    pub telemetry: Vec<EscTelemetry>,
    /// The newest Health of each process, in [`Proc::ALL`] order.
    pub health: [Option<Health>; 4],
    /// Every operating-mode record.
    pub modes: Vec<ModeState>,
    /// Mode requests sent so far (their ids are 1, 2, ...).
    requests: u64,
    subs: Subs,
}

struct Subs {
    truth: MemSubscriber<GroundTruth>,
    commands: MemSubscriber<WheelCommand>,
    telemetry: MemSubscriber<EscTelemetry>,
    health: [MemSubscriber<Health>; 4],
    modes: MemSubscriber<ModeState>,
}

/// Everything visible on `topic` for `sub` at `now_ns`, appended to `out`.
fn drain<T: Topic + Copy + Zeroed>(topic: &mut MemTopic<T>, sub: MemSubscriber<T>, now_ns: u64, out: &mut Vec<T>) {
    let mut buf = [T::zeroed(); 64];
    loop {
        let n = topic.drain_into(sub, now_ns, &mut buf).kept;
        out.extend_from_slice(&buf[..n]);
        if n < buf.len() {
            return;
        }
    }
}

/// The payloads' all-zero value.
pub(crate) trait Zeroed {
    /// All zero.
    fn zeroed() -> Self;
}

macro_rules! zeroed {
    ($($t:ty),*) => {$(impl Zeroed for $t {
        fn zeroed() -> Self {
            <$t>::zeroed()
        }
    })*};
}
zeroed!(GroundTruth, WheelCommand, EscTelemetry, Health, ModeState);

impl Run {
    /// The stack of `setup`, started at virtual time 0.
    pub(crate) fn start(setup: &Setup) -> Run {
        let opts = RunOptions {
            duration_s: Some(setup.duration_s),
            seed: Some(setup.seed),
            heading_rad: Some(setup.heading_rad),
            ..RunOptions::default()
        };
        let preset = prepared(&Preset::load(setup.preset).unwrap(), &opts);
        let mission = MissionOptions {
            stack_seed: setup.stack_seed,
            latency: LatencyKind::Measured,
            faults: FaultPlan::parse(setup.faults).unwrap(),
            motor: Some(setup.motor),
        };
        let mut cfg = stack_config(&preset, &mission).unwrap();
        cfg.daemon = cfg.daemon.with_start_mode(setup.start_mode);
        let stack = Stack::new(cfg).unwrap();
        let subs = {
            let mut b = stack.bus().borrow_mut();
            b.mode_request.open_publisher();
            b.manual_cmd.open_publisher();
            Subs {
                truth: b.ground_truth.subscribe_with_buffer(256),
                commands: b.wheel_cmd.subscribe_with_buffer(256),
                telemetry: b.telemetry.subscribe_with_buffer(256),
                health: Proc::ALL.map(|p| b.health_of(p.kind()).subscribe_with_buffer(16)),
                modes: b.mode.subscribe_with_buffer(8),
            }
        };
        Run {
            stack,
            truth: Vec::new(),
            commands: Vec::new(),
            telemetry: Vec::new(),
            health: [None; 4],
            modes: Vec::new(),
            requests: 0,
            subs,
        }
    }

    /// Runs the stack up to `t_s` seconds of world time (or the world's end), recording the bus.
    pub(crate) fn until(&mut self, t_s: f64) {
        let end_ns = START_NS + (t_s * 1e9).round() as u64;
        while self.stack.next_ns().is_some_and(|n| n <= end_ns) {
            let p = self.stack.step().unwrap();
            if p.is_none() {
                break;
            }
            self.record();
        }
        self.stack.run_until(end_ns).unwrap();
        self.record();
    }

    /// Runs the stack to the world's end.
    pub(crate) fn finish(&mut self) {
        while self.stack.step().unwrap().is_some() {
            self.record();
        }
    }

    fn record(&mut self) {
        let now = self.stack.now_ns();
        let mut b = self.stack.bus().borrow_mut();
        drain(&mut b.ground_truth, self.subs.truth, now, &mut self.truth);
        drain(&mut b.wheel_cmd, self.subs.commands, now, &mut self.commands);
        drain(&mut b.telemetry, self.subs.telemetry, now, &mut self.telemetry);
        drain(&mut b.mode, self.subs.modes, now, &mut self.modes);
        for (i, p) in Proc::ALL.iter().enumerate() {
            let mut hs = Vec::new();
            drain(b.health_of(p.kind()), self.subs.health[i], now, &mut hs);
            if let Some(h) = hs.last() {
                self.health[i] = Some(*h);
            }
        }
    }

    /// A test's `lightseek seek ACTION` now (visible to the daemon at once); its request id.
    pub(crate) fn request(&mut self, action: ModeAction) -> u64 {
        self.requests += 1;
        let now = self.stack.now_ns();
        let req = ModeRequest::new(action, CommandSource::Test, self.requests, now);
        self.stack.bus().borrow_mut().mode_request.publish(req, now);
        self.requests
    }

    /// A teleop command issued now (visible to the daemon at once), from the test's teleop.
    pub(crate) fn manual(&mut self, linear_mps: f64, angular_radps: f64) {
        self.manual_from(TELEOP, linear_mps, angular_radps);
    }

    /// A teleop command issued now by the publisher `sender` (another tool: another id), all
    /// with the same source code.
    pub(crate) fn manual_from(&mut self, sender: u128, linear_mps: f64, angular_radps: f64) {
        let now = self.stack.now_ns();
        let cmd = ManualCommand::new(CommandSource::Test, linear_mps, angular_radps, now);
        self.stack.bus().borrow_mut().manual_cmd.publish_from(sender, cmd, now);
    }

    /// World time now, seconds.
    pub(crate) fn t_s(&self) -> f64 {
        self.stack.t_s()
    }

    /// Counter `slot` of `p`'s newest Health record (0 before the first).
    pub(crate) fn counter(&self, p: Proc, slot: usize) -> u64 {
        self.health[p as usize].map_or(0, |h| h.counters[slot])
    }

    /// The newest ground-truth row.
    pub(crate) fn last(&self) -> &GroundTruth {
        self.truth.last().unwrap()
    }

    /// Rows with `from_s <= t_s < to_s`.
    pub(crate) fn rows(&self, from_s: f64, to_s: f64) -> impl Iterator<Item = &GroundTruth> {
        self.truth.iter().filter(move |r| r.t_s >= from_s && r.t_s < to_s)
    }

    /// Seconds from `from_s` to the first row from which the motor device is commanded zero up to
    /// `until_s`; `None` if it was still moving at the end of that window.
    pub(crate) fn stop_after_s(&self, from_s: f64, until_s: f64) -> Option<f64> {
        let window: Vec<&GroundTruth> = self.rows(from_s, until_s).collect();
        let first = match window.iter().rposition(|r| !stopped(r)) {
            None => window.first(),
            Some(i) => window.get(i + 1),
        }?;
        Some(first.t_s - from_s)
    }

    /// Seconds from `from_s` to the first row that moves again.
    pub(crate) fn resume_after_s(&self, from_s: f64) -> Option<f64> {
        self.truth.iter().find(|r| r.t_s >= from_s && !stopped(r)).map(|r| r.t_s - from_s)
    }

    /// First time the daemon reported SOURCE_FOUND, and the distance to the lamp then (the
    /// truth row nearest that tick).
    pub(crate) fn first_found(&self) -> Option<(f64, f64)> {
        let t = self.telemetry.iter().find(|t| t.flags.contains(TelemetryFlags::SOURCE_FOUND))?;
        let s = world_s(t.t_tick_ns);
        Some((s, self.distance_at(s)))
    }

    /// Largest distance to the lamp at any tick reporting SOURCE_FOUND (0 if none did).
    pub(crate) fn worst_found_distance_m(&self) -> f64 {
        self.telemetry
            .iter()
            .filter(|t| t.flags.contains(TelemetryFlags::SOURCE_FOUND))
            .map(|t| self.distance_at(world_s(t.t_tick_ns)))
            .fold(0.0, f64::max)
    }

    /// Distance from the sensor to the lamp at the truth row nearest `t_s`.
    pub(crate) fn distance_at(&self, t_s: f64) -> f64 {
        let i = self.truth.partition_point(|r| r.t_s < t_s).min(self.truth.len() - 1);
        distance(&self.truth[i])
    }
}

/// World seconds of a virtual-clock stamp.
pub(crate) fn world_s(t_ns: u64) -> f64 {
    t_ns.saturating_sub(START_NS) as f64 * 1e-9
}

/// Sensor-to-lamp distance of a row.
pub(crate) fn distance(r: &GroundTruth) -> f64 {
    (r.x_m - r.src_x_m).hypot(r.y_m - r.src_y_m)
}

/// The motor device was commanded to stand still in this row.
pub(crate) fn stopped(r: &GroundTruth) -> bool {
    r.cmd_v_mps == 0.0 && r.cmd_w_radps == 0.0
}

/// When the robot settled: the first row from which it stays within `radius_m` of the lamp to
/// the end of `rows`.
pub(crate) fn settled_s<'a>(rows: impl IntoIterator<Item = &'a GroundTruth>, radius_m: f64) -> Option<f64> {
    let mut settled = None;
    for r in rows {
        if distance(r) > radius_m {
            settled = None;
        } else if settled.is_none() {
            settled = Some(r.t_s);
        }
    }
    settled
}
