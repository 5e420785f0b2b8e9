//! One closed-loop run: physics at `physics_dt_s`, the sensor model, and the real controller
//! ticking at its own `dt_s`, exactly as the daemon would drive it.

use lightseek_core::{
    Design, DriveCommand, Esc, EscCounters, Measurement, Objective, Odometry, Pose, drive_command,
};
use lightseek_world::{Field, HolonomicPoint, LightSensor, Tb3Plant, axle_pose_for_sensor_at};
use nalgebra::Vector2;

use crate::metrics::Summary;
use crate::preset::{PlantConfig, Preset, PresetError};
use crate::trace::{Trace, TraceRow};

/// Options for one run beyond the preset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    pub design: Option<Design>,
    pub duration_s: Option<f64>,
    /// Keep one trace row per this many control ticks (1 = every tick).
    pub record_every: u32,
    /// Replaces the sensor noise seed (sweeps vary it).
    pub seed: Option<u64>,
    /// Replaces the TB3's true start heading (sweeps vary it).
    pub heading_rad: Option<f64>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { design: None, duration_s: None, record_every: 10, seed: None, heading_rad: None }
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub design: Design,
    pub trace: Trace,
    pub summary: Summary,
}

enum Plant {
    Holonomic(HolonomicPoint),
    Tb3 { plant: Tb3Plant, odometry: Odometry },
}

impl Plant {
    fn sensor_point(&self) -> Vector2<f64> {
        match self {
            Plant::Holonomic(p) => p.position(),
            Plant::Tb3 { plant, .. } => plant.sensor_point(),
        }
    }
}

/// Peak values seen over a run, for the summary.
#[derive(Debug, Clone, Copy, Default)]
pub struct Peaks {
    /// Largest planar speed the ESC asked for.
    pub demand_speed_mps: f64,
    /// Largest ratio of a demand to its limit (TB3; > 1 means saturation was needed).
    pub demand_ratio: f64,
    pub linear_mps: f64,
    pub angular_radps: f64,
    pub wheel_radps: f64,
    pub saturated_ticks: u64,
    pub ticks: u64,
}

/// Runs one preset with one design.
pub fn run(preset: &Preset, opts: &RunOptions) -> Result<RunResult, PresetError> {
    let mut preset = preset.clone();
    if let Some(d) = opts.design {
        preset.controller.esc.design = d;
    }
    if let Some(d) = opts.duration_s {
        preset.duration_s = d;
    }
    if let Some(s) = opts.seed {
        preset.sensor.seed = s;
    }
    if let (Some(h), PlantConfig::Tb3 { heading_rad, .. }) = (opts.heading_rad, &mut preset.plant) {
        *heading_rad = h;
    }
    preset.validate()?;

    let mut esc = Esc::new(preset.controller).map_err(|e| preset.controller_error(e))?;
    let mut sensor = LightSensor::new(preset.sensor).map_err(|e| preset.world_error("sensor", e))?;
    let geometry = preset.geometry();
    let mut plant = match (&preset.plant, geometry) {
        (PlantConfig::Holonomic { start }, _) => Plant::Holonomic(HolonomicPoint::new(start[0], start[1])),
        (PlantConfig::Tb3 { start, heading_rad, params, .. }, Some((geometry, _))) => {
            let axle = axle_pose_for_sensor_at(start[0], start[1], *heading_rad, params.sensor_offset_m);
            let plant = Tb3Plant::new(*params, axle).map_err(|e| preset.world_error("plant.params", e))?;
            let mut odometry = Odometry::new(geometry, params.ticks_per_rev, Pose::default());
            let (l, r) = plant.encoder_ticks();
            odometry.update(l, r);
            Plant::Tb3 { plant, odometry }
        }
        (PlantConfig::Tb3 { .. }, None) => return Err(preset.invalid("plant", "a TB3 plant has a geometry".into())),
    };

    let dt_phys = preset.physics_dt_s;
    let steps_per_tick = (preset.controller.dt_s / dt_phys).round() as u64;
    let total_steps = (preset.duration_s / dt_phys).round() as u64;
    let record_every = u64::from(opts.record_every.max(1));
    let mut trace = Trace::with_capacity((total_steps / steps_per_tick / record_every + 2) as usize);
    let mut peaks = Peaks::default();
    let mut pending: Option<Measurement> = None;
    let mut command = [0.0_f64; 2];
    let mut last_drive = DriveCommand::default();
    let field = &preset.field;
    let objective = preset.controller.esc.objective;

    for k in 0..total_steps {
        let t_s = k as f64 * dt_phys;
        let p = plant.sensor_point();
        if let Some(r) = sensor.poll(t_s, || field.value(t_s, p)) {
            // Newest reading wins; the controller sees it at its next tick.
            pending = Some(Measurement { t_s: r.t_measured_s, value: r.value });
        }
        if k.is_multiple_of(steps_per_tick) {
            let tick = k / steps_per_tick;
            let theta_odom = match &mut plant {
                Plant::Tb3 { plant, odometry } => {
                    let (l, r) = plant.encoder_ticks();
                    odometry.update(l, r).theta_rad
                }
                Plant::Holonomic(_) => 0.0,
            };
            let out = esc.step(t_s, pending.take());
            peaks.ticks += 1;
            peaks.demand_speed_mps = peaks.demand_speed_mps.max(out.ux_mps.hypot(out.uy_mps));
            match geometry {
                Some((g, limits)) => {
                    let cmd = drive_command(out.ux_mps, out.uy_mps, theta_odom, &g, &limits);
                    peaks.demand_ratio = peaks.demand_ratio.max(cmd.demand_ratio);
                    if cmd.scale < 1.0 {
                        peaks.saturated_ticks += 1;
                    }
                    peaks.linear_mps = peaks.linear_mps.max(cmd.twist.linear_mps.abs());
                    peaks.angular_radps = peaks.angular_radps.max(cmd.twist.angular_radps.abs());
                    peaks.wheel_radps = peaks
                        .wheel_radps
                        .max(cmd.wheels.left_radps.abs())
                        .max(cmd.wheels.right_radps.abs());
                    command = [cmd.wheels.left_radps, cmd.wheels.right_radps];
                    last_drive = cmd;
                }
                None => command = [out.ux_mps, out.uy_mps],
            }
            if tick.is_multiple_of(record_every) {
                let src = field.source(t_s);
                let light = field.value(t_s, p);
                let (f, grad) = true_objective(field, objective, t_s, p);
                let theta = match &plant {
                    Plant::Tb3 { plant, .. } => plant.pose().theta_rad,
                    Plant::Holonomic(_) => 0.0,
                };
                trace.push(TraceRow {
                    t: t_s,
                    x: p.x,
                    y: p.y,
                    f,
                    a_x: out.a[0],
                    a_y: out.a[1],
                    src_x: src.x,
                    src_y: src.y,
                    theta,
                    light,
                    f_meas: out.f,
                    grad_x: out.grad_hat[0],
                    grad_y: out.grad_hat[1],
                    true_grad_x: grad.x,
                    true_grad_y: grad.y,
                    j_x: out.j[0],
                    j_y: out.j[1],
                    ux: out.ux_mps,
                    uy: out.uy_mps,
                    v: last_drive.twist.linear_mps,
                    omega: last_drive.twist.angular_radps,
                    wheel_l: last_drive.wheels.left_radps,
                    wheel_r: last_drive.wheels.right_radps,
                });
            }
        }
        match &mut plant {
            Plant::Holonomic(h) => h.step(dt_phys, command[0], command[1]),
            Plant::Tb3 { plant, .. } => plant.step(dt_phys, command[0], command[1]),
        }
    }

    let counters: EscCounters = esc.counters();
    let summary = Summary::compute(&preset, &trace, &peaks, esc.amplitudes(), counters);
    Ok(RunResult { design: preset.controller.esc.design, trace, summary })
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
