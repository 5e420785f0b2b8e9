//! One control tick, free of I/O: the inputs since the last tick in, a safe command and
//! telemetry out.
//! `lightseekd` feeds it from the bus, the offline simulator from its world, tests directly.

use lightseek_bus::{CommandFlags, EscTelemetry, LightFlags, LightSample, TelemetryFlags, WheelCommand, WheelState};
use lightseek_core::{Esc, EscFault, Measurement, MeasurementModel, Pose, TickFlags, drive_command};

use crate::config::{DriveConfig, ValidControllerConfig};

mod input;
mod odometry;

use input::{InputWatch, Reading, fresh};
use odometry::{Motion, WheelReading};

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

/// The bus's wheel state as the tick reads it.
fn wheel_reading(w: &WheelState) -> WheelReading {
    WheelReading { seq: w.seq, t_ns: w.t_ns, left_ticks: w.left_ticks, right_ticks: w.right_ticks }
}

/// The bus's light sample as the tick reads it.
fn reading(s: &LightSample) -> Reading {
    Reading {
        seq: s.seq,
        t_read_ns: s.t_read_ns,
        value: s.value,
        first_after_reset: s.flags.contains(LightFlags::FIRST_AFTER_RESET),
    }
}

fn secs(ns: u64, t0_ns: u64) -> f64 {
    ns.saturating_sub(t0_ns) as f64 * 1e-9
}

/// The control state between ticks.
#[derive(Debug)]
pub struct Control {
    drive: DriveConfig,
    /// New samples, frozen and stale input (stage 2).
    input: InputWatch,
    esc: Esc,
    /// Heading and the sensor point's track (stage 1).
    motion: Motion,
    t0_ns: u64,
    counters: ControlCounters,
}

impl Control {
    /// `t0_ns` is the monotonic time that becomes t = 0 of the controller's clock.
    pub fn new(cfg: &ValidControllerConfig, t0_ns: u64) -> Self {
        let drive = *cfg.drive();
        let displacement = cfg.config().gekf.model == MeasurementModel::Displacement;
        Control {
            drive,
            input: InputWatch::new(cfg),
            esc: cfg.new_esc(),
            motion: Motion::new(&drive, displacement, t0_ns),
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

    /// Runs the tick that starts at `now_ns` with every light sample that arrived since the
    /// last tick (oldest first; repeats are recognised by `seq` and skipped) and the newest
    /// wheel state. Each fresh sample goes through the estimator at its own time stamp, so a
    /// sensor faster than the loop loses nothing.
    pub fn tick(&mut self, now_ns: u64, light: &[LightSample], wheels: Option<&WheelState>) -> TickOutput {
        let out = self.tick_inner(now_ns, light, wheels);
        self.motion.hold(out.planar);
        out
    }

    fn tick_inner(&mut self, now_ns: u64, light: &[LightSample], wheels: Option<&WheelState>) -> TickOutput {
        self.counters.ticks += 1;
        let theta = self.motion.advance(now_ns, wheels.map(wheel_reading));

        // First the bookkeeping that decides staleness, then (only when fresh) the estimator:
        // a stale tick feeds nothing, as the filters restart after the gap.
        let input = self.input.observe(light.iter().map(reading), self.esc.is_found(), now_ns);
        self.counters.samples_received += input.fresh;
        let (stale, stale_changed, t_sample_ns) = (input.stale, input.stale_changed, input.t_sample_ns);
        if stale_changed == Some(true) {
            // The next sample after a gap must not be differenced against the last good one.
            self.esc.reset_filters();
        }

        let mut out = TickOutput {
            command: WheelCommand::zeroed(),
            telemetry: EscTelemetry::zeroed(),
            stale_changed,
            planar: PlanarDemand::default(),
            demand_ratio: 0.0,
        };
        let (command, telemetry) = (&mut out.command, &mut out.telemetry);
        command.t_tick_ns = now_ns;
        command.t_sample_ns = t_sample_ns;
        telemetry.t_sample_ns = t_sample_ns;
        telemetry.tick = self.counters.ticks;
        telemetry.theta_rad = theta;

        if stale {
            self.counters.stale_ticks += 1;
            command.flags.insert(CommandFlags::STALE_INPUT);
            telemetry.flags.insert(TelemetryFlags::STALE_INPUT);
            let a = self.esc.amplitudes();
            (telemetry.a_x, telemetry.a_y) = (a[0], a[1]);
            return out;
        }

        let mut flags = TickFlags::default();
        for s in fresh(light.iter().map(reading), input.seq_before) {
            if s.first_after_reset {
                // The device restarted: do not difference against samples from before.
                self.esc.reset_filters();
            }
            let point = self.motion.point_at(s.t_read_ns);
            let m = Measurement { t_s: secs(s.t_read_ns, self.t0_ns), value: s.value };
            match self.esc.measure_at(m, point) {
                Ok(o) => flags.gekf_updated |= o.gekf_updated,
                // Later samples re-anchor the reset filters; this tick commands zero.
                Err(EscFault) => flags.fault = true,
            }
        }
        let esc = if flags.fault { self.esc.fault_tick() } else { self.esc.advance(secs(now_ns, self.t0_ns), flags) };
        if esc.flags.gekf_updated {
            self.counters.gekf_updates += 1;
            telemetry.flags.insert(TelemetryFlags::GEKF_UPDATED);
        }
        if esc.flags.found {
            telemetry.flags.insert(TelemetryFlags::SOURCE_FOUND);
        }
        telemetry.f = esc.f;
        telemetry.fx = esc.fx;
        telemetry.fy = esc.fy;
        (telemetry.a_x, telemetry.a_y) = (esc.a[0], esc.a[1]);
        (telemetry.grad_x, telemetry.grad_y) = (esc.grad_hat[0], esc.grad_hat[1]);
        (telemetry.j_x, telemetry.j_y) = (esc.j[0], esc.j[1]);
        telemetry.filter_resets = u32::try_from(self.esc.counters().filter_resets).unwrap_or(u32::MAX);
        if esc.flags.fault {
            command.flags.insert(CommandFlags::FILTER_RESET);
            telemetry.flags.insert(TelemetryFlags::FILTER_RESET);
            return out;
        }
        match self.drive {
            DriveConfig::Holonomic {} => {
                if !(esc.ux_mps.is_finite() && esc.uy_mps.is_finite()) {
                    command.flags.insert(CommandFlags::FILTER_RESET);
                    return out;
                }
            }
            DriveConfig::DiffDrive { geometry, limits, .. } => {
                let drive = drive_command(esc.ux_mps, esc.uy_mps, theta, &geometry, &limits);
                if drive.refused {
                    command.flags.insert(CommandFlags::FILTER_RESET);
                    return out;
                }
                if drive.scale < 1.0 {
                    command.flags.insert(CommandFlags::SATURATED);
                    telemetry.flags.insert(TelemetryFlags::SATURATED);
                }
                command.left_radps = drive.wheels.left_radps;
                command.right_radps = drive.wheels.right_radps;
                command.linear_mps = drive.twist.linear_mps;
                command.angular_radps = drive.twist.angular_radps;
                out.demand_ratio = drive.demand_ratio;
            }
        }
        (telemetry.ux_mps, telemetry.uy_mps) = (esc.ux_mps, esc.uy_mps);
        out.planar = PlanarDemand { ux_mps: esc.ux_mps, uy_mps: esc.uy_mps };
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
