//! One control tick, free of I/O: the inputs since the last tick in, a safe command and
//! telemetry out.
//! `lightseekd` feeds it from the bus, the offline simulator from its world, tests directly.
//!
//! [`Control::tick`] is a sequence of stages, one concern each, each tested on its own:
//! `odometry` (heading and the sensor point's track), `input` (new samples by `seq`, frozen and
//! stale input), `estimator` (each sample measured at its read time, one step), `faults` (stop
//! on stale input, a filter fault or an unusable demand, with `drive` mapping the demand) and
//! `telemetry` (the bus's command and telemetry). The inputs are domain readings
//! ([`LightReading`], [`WheelReading`]; [`crate::reading`] alone turns the bus's payloads into
//! them), so neither the tick nor a stage unpacks a payload; the bus's payloads appear only in
//! the outputs ([`TickOutput`], built by `telemetry`, and [`Control::stop_command`]).

use lightseek_core::{Esc, MeasurementModel, Pose};
use lightseek_msg::{CommandFlags, EscTelemetry, WheelCommand};

use crate::config::{DriveConfig, ValidControllerConfig};
use crate::reading::{LightReading, Neighbour, WheelReading};

mod drive;
mod estimator;
mod faults;
pub mod fleet;
mod input;
mod odometry;
mod telemetry;

use estimator::estimate;
use faults::{Decision, Estimate};
use fleet::{Fleet, Me};
use input::{InputWatch, fresh};
use odometry::Motion;
use telemetry::Frame;

/// Counters for health reporting.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ControlCounters {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that commanded zero because the light input was stale or frozen.
    pub stale_ticks: u64,
    /// Light samples seen for the first time (by `seq`).
    pub samples_received: u64,
    /// Ticks on which the GEKF processed a measurement.
    pub gekf_updates: u64,
}

/// The planar velocity of the sensor point that a tick asks for.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanarDemand {
    /// Along the world (odometry) x axis.
    pub ux_mps: f64,
    /// Along the world (odometry) y axis.
    pub uy_mps: f64,
}

/// One tick's output.
#[derive(Debug, Clone, Copy)]
pub struct TickOutput {
    /// The wheel command to publish (zero speeds for a holonomic drive: see `planar`).
    pub command: WheelCommand,
    /// The controller's state for plots and logs.
    pub telemetry: EscTelemetry,
    /// The input went stale (true) or came back (false) this tick.
    pub stale_changed: Option<bool>,
    /// The ESC's demand after the safety checks: zero when the tick stopped (stale input,
    /// filter fault, non-finite demand). For a holonomic drive this is the command the point
    /// robot follows; for a diff drive it is what the wheel command was mapped from (before
    /// saturation).
    pub planar: PlanarDemand,
    /// The demand's largest ratio to a drive limit (> 1: it was scaled down); 0 when the tick
    /// stopped or the drive has no limits (holonomic).
    pub demand_ratio: f64,
}

/// What the controller shares with a fleet after a tick (the daemon publishes it as
/// `GradientEstimate`): where its sensor point is by its odometry, the newest reading, the
/// gradient it steers by and how sure its filter is.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SharedEstimate {
    /// The sensor point by the odometry (the point robot: its integrated demand); `None`
    /// before the first wheel reading.
    pub point: Option<[f64; 2]>,
    /// The odometry's heading.
    pub theta_rad: f64,
    /// The newest reading's raw value and read time; `None` before the first.
    pub newest: Option<(f64, u64)>,
    /// The objective at the newest sample the estimator took.
    pub f: f64,
    /// The gradient estimate.
    pub grad: [f64; 2],
    /// The GEKF's gradient covariance.
    pub cov: [[f64; 2]; 2],
    /// The estimator ran on fresh input since its last reset and its covariance is finite.
    pub valid: bool,
    /// The controller reports the source found.
    pub found: bool,
    /// The light input is stale.
    pub stale: bool,
}

/// The control state between ticks.
#[derive(Debug)]
pub struct Control {
    /// Heading and the sensor point's track (`odometry`).
    motion: Motion,
    /// New samples, frozen and stale input (`input`).
    input: InputWatch,
    /// The controller the estimator stage feeds and steps.
    esc: Esc,
    /// What the demand is mapped to (`drive`).
    drive: DriveConfig,
    /// The other robots as their reports left them (`fleet`).
    fleet: Fleet,
    /// The newest fresh reading (raw value, read time).
    newest: Option<(f64, u64)>,
    /// The objective at the last tick and whether the estimate is shareable.
    last_f: f64,
    estimate_valid: bool,
    t0_ns: u64,
    counters: ControlCounters,
}

impl Control {
    /// `t0_ns` is the monotonic time that becomes t = 0 of the controller's clock.
    pub fn new(cfg: &ValidControllerConfig, t0_ns: u64) -> Self {
        let drive = *cfg.drive();
        let displacement = cfg.config().gekf.model == MeasurementModel::Displacement;
        Control {
            motion: Motion::new(&drive, displacement, t0_ns),
            input: InputWatch::new(cfg),
            esc: cfg.new_esc(),
            drive,
            fleet: Fleet::default(),
            newest: None,
            last_f: 0.0,
            estimate_valid: false,
            t0_ns,
            counters: ControlCounters::default(),
        }
    }

    /// Counters since [`Control::new`].
    pub fn counters(&self) -> ControlCounters {
        self.counters
    }

    /// The controller itself (amplitudes, its own counters).
    pub fn esc(&self) -> &Esc {
        &self.esc
    }

    /// The pose odometry believes (axle midpoint, from the first wheel state); `None` for a
    /// holonomic drive.
    pub fn odometry_pose(&self) -> Option<Pose> {
        self.motion.pose()
    }

    /// True while the input is stale (no sample yet, too old, or frozen).
    pub fn is_stale(&self) -> bool {
        self.input.is_stale()
    }

    /// The monotonic time that is t = 0 of the controller's clock (`Control::new`'s `t0_ns`).
    pub fn t0_ns(&self) -> u64 {
        self.t0_ns
    }

    /// What the controller shares with a fleet, as of the last tick.
    pub fn shared_estimate(&self) -> SharedEstimate {
        let cov = self.esc.gekf().gradient_covariance();
        let finite = cov.iter().flatten().all(|v| v.is_finite());
        SharedEstimate {
            point: self.motion.sensor_point(),
            theta_rad: self.motion.pose().map_or(0.0, |p| p.theta_rad),
            newest: self.newest,
            f: self.last_f,
            grad: self.esc.gradient(),
            cov,
            valid: self.estimate_valid && finite && !self.input.is_stale(),
            found: self.esc.is_found(),
            stale: self.input.is_stale(),
        }
    }

    /// Runs the tick that starts at `now_ns` with every light reading that arrived since the
    /// last tick (oldest first; repeats are recognised by `seq` and skipped) and the newest
    /// wheel reading. Each fresh reading goes through the estimator at its own time stamp, so a
    /// sensor faster than the loop loses nothing.
    ///
    /// `light` is anything that iterates the readings with a cloneable iterator: the tick walks
    /// them twice (the staleness check first, then, unless stale, the estimator's feed), and a
    /// clone replays them without a buffer. A caller holding the bus's samples passes
    /// `samples.iter().map(LightReading::from)` (a clone is two pointers): the samples are
    /// converted as the tick reads them, with no second buffer to fill and nothing allocated;
    /// a test passes an array of readings.
    ///
    /// `neighbours` are the fleet link's reports that arrived since the last tick (any order;
    /// empty for a robot alone, which then runs exactly the single-robot tick): the tick keeps
    /// them in a fixed table ([`fleet`]).
    ///
    /// The body is the stages in order (see the module's documentation).
    pub fn tick<L>(
        &mut self,
        now_ns: u64,
        light: L,
        wheels: Option<WheelReading>,
        neighbours: &[Neighbour],
    ) -> TickOutput
    where
        L: IntoIterator<Item = LightReading>,
        L::IntoIter: Clone,
    {
        self.counters.ticks += 1;
        let light = light.into_iter();
        let samples = || light.clone();
        let theta_rad = self.motion.advance(now_ns, wheels);
        // Staleness is decided before the estimator, which a stale tick does not feed: the
        // filters restart after the gap.
        let input = self.input.observe(samples(), self.esc.is_found(), now_ns);
        self.counters.samples_received += input.fresh;
        if let Some(s) = fresh(samples(), input.seq_before).last() {
            self.newest = Some((s.value_raw, s.t_read_ns));
        }
        self.fleet.take(neighbours, self.newest.map_or(0.0, |(v, _)| v));
        if input.stale_changed == Some(true) {
            // The next sample after a gap must not be differenced against the last good one.
            self.esc.reset_filters();
            self.estimate_valid = false;
        }
        let decision = if input.stale {
            self.counters.stale_ticks += 1;
            Decision::Stale { amplitudes: self.esc.amplitudes() }
        } else {
            let motion = &self.motion;
            let fleet = &self.fleet;
            let fresh = fresh(samples(), input.seq_before);
            let assist = |esc: &Esc| {
                if fleet.is_empty() {
                    return None;
                }
                fleet.assist(now_ns, motion.sensor_point(), esc.gradient(), esc.gekf().gradient_covariance())
            };
            let mut esc = estimate(&mut self.esc, fresh, |t_ns| motion.point_at(t_ns), assist, self.t0_ns, now_ns);
            self.counters.gekf_updates += u64::from(esc.flags.gekf_updated);
            if esc.flags.gekf_updated {
                self.estimate_valid = true;
            }
            if esc.flags.fault {
                self.estimate_valid = false;
            }
            self.last_f = esc.f;
            if !fleet.is_empty()
                && !esc.flags.fault
                && let (Some(point), Some((value_raw, _))) = (motion.sensor_point(), self.newest)
            {
                let approach = self.esc.approach();
                let me = Me {
                    point,
                    value_raw,
                    found: esc.flags.found,
                    grad: esc.grad_hat,
                    reference_grad: approach.reference_grad(),
                    near: approach.is_near(),
                };
                [esc.ux_mps, esc.uy_mps] = fleet.separate(now_ns, me, [esc.ux_mps, esc.uy_mps]);
            }
            let filter_resets = self.esc.counters().filter_resets;
            faults::decide(Estimate { esc, filter_resets }, &self.drive, theta_rad)
        };
        let frame = Frame {
            now_ns,
            t_sample_ns: input.t_sample_ns,
            tick: self.counters.ticks,
            theta_rad,
            stale_changed: input.stale_changed,
        };
        let out = telemetry::pack(frame, &decision);
        self.motion.hold(out.planar);
        out
    }

    /// The command to send when stopping on purpose.
    pub fn stop_command(now_ns: u64) -> WheelCommand {
        let mut c = WheelCommand::zeroed();
        c.t_tick_ns = now_ns;
        c.flags.insert(CommandFlags::STOPPED);
        c
    }
}
