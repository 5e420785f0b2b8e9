//! One closed-loop run: the world's physics at its own step and, at the controller's `dt_s`,
//! the robot's own control tick ([`lightseek_control::Control::tick`]) fed the way the daemon
//! feeds it from the bus: each sensor reading becomes a [`LightSample`], the plant's encoders
//! a [`WheelState`], the tick's command goes through the preset's motor path to the wheels.
//! So a run sees what the robot sees: sensor gaps and resets, stale and frozen input, the
//! stop on stale input, saturation and the motor's command resolution.

use lightseek_control::{Control, DriveConfig, LightReading, TickOutput, WheelReading, seconds_to_ns};
use lightseek_core::{Design, Objective};
use lightseek_emu::motor_path::applied_wheels;
use lightseek_msg::{LightFlags, LightSample, WheelCommand, WheelState};
use lightseek_tb3::{DriveLimits, MotorKind, Twist, WheelSpeeds};
use lightseek_world::{Field, Plant, PlantCommand, SensorReading, World};
use nalgebra::Vector2;

use crate::metrics::{Peaks, Summary};
use crate::preset::{Preset, PresetError};
use crate::trace::{Trace, TraceRow};

/// Options for one run beyond the preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Replaces the preset's design.
    pub design: Option<Design>,
    /// Replaces the preset's duration.
    pub duration_s: Option<f64>,
    /// Keep one trace row per this many control ticks (1 = every tick).
    pub record_every: u32,
    /// Replaces the sensor noise seed (sweeps vary it).
    pub seed: Option<u64>,
    /// Replaces the TB3's true start heading (sweeps vary it).
    pub heading_rad: Option<f64>,
}

impl RunOptions {
    /// `preset` with these options applied (design, duration, seed, heading): what every
    /// runner of a scenario runs.
    pub fn applied_to(&self, preset: &Preset) -> Preset {
        let mut preset = preset.clone();
        if let Some(d) = self.design {
            preset.controller.esc.design = d;
        }
        if let Some(d) = self.duration_s {
            preset.duration_s = d;
        }
        if let Some(s) = self.seed {
            preset.set_seed(s);
        }
        if let Some(h) = self.heading_rad {
            preset.set_heading_rad(h);
        }
        preset
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { design: None, duration_s: None, record_every: 10, seed: None, heading_rad: None }
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The design that ran.
    pub design: Design,
    /// The recorded rows.
    pub trace: Trace,
    /// The numbers.
    pub summary: Summary,
}

/// One control tick of a run: its inputs exactly as the daemon would get them from the bus,
/// and its output. Replaying the inputs through another caller of the tick must give the same
/// output bit for bit.
#[derive(Debug, Clone, Copy)]
pub struct TickRecord<'a> {
    /// The tick's time on the controller's clock (t = 0 at the start of the run).
    pub now_ns: u64,
    /// Every light sample that arrived since the previous tick, oldest first.
    pub light: &'a [LightSample],
    /// The wheel state read this tick (none for the point robot).
    pub wheels: Option<WheelState>,
    /// What the tick returned.
    pub output: TickOutput,
}

/// The bus payload a sensor driver would publish for `reading`, as the `seq`-th sample.
pub fn light_sample(reading: &SensorReading, seq: u64) -> LightSample {
    let mut s = LightSample::zeroed();
    s.seq = seq;
    s.t_read_ns = seconds_to_ns(reading.t_measured_s);
    s.t_publish_ns = seconds_to_ns(reading.t_delivered_s);
    s.device_seq = seq as u32;
    s.device_ms = (reading.t_measured_s * 1e3) as u32;
    s.value = reading.value;
    if reading.first_after_reset {
        s.flags.insert(LightFlags::FIRST_AFTER_RESET);
    }
    s
}

/// The bus payload a motor bridge would publish for the plant's encoders, as the `seq`-th state.
fn wheel_state(plant: &Plant, seq: u64, now_ns: u64) -> Option<WheelState> {
    let Plant::Tb3(p) = plant else { return None };
    let (left_ticks, right_ticks) = p.encoder_ticks();
    let (left_radps, right_radps) = p.wheel_speeds_radps();
    let mut w = WheelState::zeroed();
    w.seq = seq;
    w.t_ns = now_ns;
    (w.left_ticks, w.right_ticks) = (left_ticks, right_ticks);
    (w.left_radps, w.right_radps) = (left_radps, right_radps);
    w.cmd_seq_applied = seq.saturating_sub(1);
    Some(w)
}

/// What the wheels are told for `command` on the `motor` path (exactly the command without one).
pub fn applied_command(command: &WheelCommand, motor: Option<MotorKind>, limits: &DriveLimits) -> WheelSpeeds {
    let wheels = WheelSpeeds { left_radps: command.left_radps, right_radps: command.right_radps };
    match motor {
        Some(kind) => {
            let twist = Twist { linear_mps: command.linear_mps, angular_radps: command.angular_radps };
            applied_wheels(kind, twist, wheels, limits)
        }
        None => wheels,
    }
}

/// The plant command for one tick's output: the planar demand for the point robot, the motor
/// path's wheel speeds for the TB3.
fn plant_command(out: &TickOutput, drive: &DriveConfig, motor: Option<MotorKind>) -> PlantCommand {
    match drive {
        DriveConfig::Holonomic {} => PlantCommand::Velocity { ux_mps: out.planar.ux_mps, uy_mps: out.planar.uy_mps },
        DriveConfig::DiffDrive { limits, .. } => {
            let w = applied_command(&out.command, motor, limits);
            PlantCommand::Wheels { left_radps: w.left_radps, right_radps: w.right_radps }
        }
    }
}

/// Runs one preset with one design.
pub fn run(preset: &Preset, opts: &RunOptions) -> Result<RunResult, PresetError> {
    run_with(preset, opts, |_| {})
}

/// [`run`], handing every control tick's inputs and output to `on_tick` (the bit-identical
/// tick test replays them through the daemon's code path).
pub fn run_with(
    preset: &Preset,
    opts: &RunOptions,
    mut on_tick: impl FnMut(&TickRecord<'_>),
) -> Result<RunResult, PresetError> {
    let preset = opts.applied_to(preset);
    let controller = preset.validate()?;
    let mut world = World::new(&preset.world).map_err(|e| preset.world_error(e))?;
    let mut control = Control::new(&controller, 0);
    let drive = *controller.drive();

    let dt_s = world.dt_s();
    let dt_ns = seconds_to_ns(dt_s);
    let steps_per_tick = (preset.controller.dt_s / dt_s).round() as u64;
    let total_steps = (preset.duration_s / dt_s).round() as u64;
    let record_every = u64::from(opts.record_every.max(1));
    let mut trace = Trace::with_capacity((total_steps / steps_per_tick / record_every + 2) as usize);
    let mut peaks = Peaks::default();
    // Every sample since the last tick, as the daemon drains the bus; a few per tick at most.
    let mut light: Vec<LightSample> = Vec::with_capacity(8);
    let mut light_seq = 0_u64;
    let mut command = match drive {
        DriveConfig::Holonomic {} => PlantCommand::Velocity { ux_mps: 0.0, uy_mps: 0.0 },
        DriveConfig::DiffDrive { .. } => PlantCommand::Wheels { left_radps: 0.0, right_radps: 0.0 },
    };
    let objective = preset.controller.esc.objective;

    for k in 0..total_steps {
        if let Some(r) = world.poll_sensor() {
            // The tick sees it at its next start, with any others that came meanwhile.
            light_seq += 1;
            light.push(light_sample(&r, light_seq));
        }
        if k.is_multiple_of(steps_per_tick) {
            let tick = k / steps_per_tick;
            let now_ns = k * dt_ns;
            let wheels = wheel_state(world.plant(), tick + 1, now_ns);
            let out = control.tick(
                now_ns,
                light.iter().map(LightReading::from),
                wheels.as_ref().map(WheelReading::from),
                &[],
            );
            on_tick(&TickRecord { now_ns, light: &light, wheels, output: out });
            light.clear();
            peaks.record(&out);
            command = plant_command(&out, &drive, preset.motor);
            if tick.is_multiple_of(record_every) {
                trace.push(trace_row(&world, objective, &out));
            }
        }
        world.advance(command).map_err(|e| preset.invalid("world.plant.kind", e.to_string()))?;
    }

    let summary = Summary::compute(&preset, &trace, &peaks, control.esc().amplitudes(), control.esc().counters());
    Ok(RunResult { design: preset.controller.esc.design, trace, summary })
}

/// One trace row: the world's ground truth now and the tick's telemetry and command.
pub fn trace_row(world: &World, objective: Objective, out: &TickOutput) -> TraceRow {
    let truth = world.ground_truth();
    let p = truth.sensor_point;
    let (f, grad) = true_objective(world.field(), objective, truth.t_s, p);
    let (tel, cmd) = (&out.telemetry, &out.command);
    TraceRow {
        t: truth.t_s,
        x: p.x,
        y: p.y,
        f,
        a_x: tel.a_x,
        a_y: tel.a_y,
        src_x: truth.source.x,
        src_y: truth.source.y,
        theta: truth.pose.theta_rad,
        light: truth.true_light,
        f_meas: tel.f,
        grad_x: tel.grad_x,
        grad_y: tel.grad_y,
        true_grad_x: grad.x,
        true_grad_y: grad.y,
        j_x: tel.j_x,
        j_y: tel.j_y,
        ux: out.planar.ux_mps,
        uy: out.planar.uy_mps,
        v: cmd.linear_mps,
        omega: cmd.angular_radps,
        wheel_l: cmd.left_radps,
        wheel_r: cmd.right_radps,
    }
}

/// The controller's objective evaluated on the true field, and its gradient, so the trace can
/// compare the estimate with the truth in the same units.
fn true_objective(field: &Field, objective: Objective, t_s: f64, p: Vector2<f64>) -> (f64, Vector2<f64>) {
    let value = field.value(t_s, p);
    let grad = field.gradient(t_s, p);
    let grad = match objective {
        Objective::Linear => grad,
        Objective::Log { floor } if value > floor => grad / value,
        // Clamped at the floor: flat.
        Objective::Log { .. } => Vector2::zeros(),
    };
    (objective.apply(value), grad)
}
