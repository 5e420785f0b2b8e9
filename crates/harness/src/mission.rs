//! A preset's run through the whole stack in virtual time: the same [`RunResult`] (trace,
//! summary) as the offline simulator's bare tick ([`lightseek_sim::run_with`]), with every
//! control tick handed to `on_tick` as [`TickRecord`], so `simulate`, `matrix` and `sweep`
//! judge either path the same way (docs/deterministic.md says where they differ).

use lightseek_control::TickOutput;
use lightseek_daemon::{DaemonConfig, StartMode};
use lightseek_emu::FakeSensor;
use lightseek_sim::run::trace_row;
use lightseek_sim::{Peaks, Preset, PresetError, RunOptions, RunResult, Summary, TickRecord, Trace};
use lightseek_tb3::MotorKind;
use lightseek_tb3_sim::faults::FaultPlan;
use lightseek_tb3_sim::node::{LightSource, WorldSettings};
use lightseek_world::{PlantConfig, World};

use crate::stack::{LatencyKind, Proc, Stack, StackConfig, StackError};

/// What a mission adds to the bare tick's options.
#[derive(Debug, Clone, Default)]
pub struct MissionOptions {
    /// Seeds the latency draws (the world's own noise seed is the preset's, or `run.seed`).
    pub stack_seed: u64,
    /// Which latencies.
    pub latency: LatencyKind,
    /// Faults injected by the world (tb3-sim's `--faults` schedule).
    pub faults: FaultPlan,
    /// The motor device; the preset's, or the OpenCR.
    pub motor: Option<MotorKind>,
}

/// Why a mission could not run.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The preset is invalid, or not a TB3 (the stack drives wheels).
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// A process's configuration was refused.
    #[error("{process}: {message}")]
    Config {
        /// Which process.
        process: &'static str,
        /// What it said.
        message: String,
    },
    /// The run failed.
    #[error(transparent)]
    Stack(#[from] StackError),
}

fn config_error(process: &'static str) -> impl FnOnce(String) -> MissionError {
    move |message| MissionError::Config { process, message }
}

/// The preset with the run's options applied (design, duration, seed, heading), as the bare
/// tick applies them ([`RunOptions::applied_to`]).
pub fn prepared(preset: &Preset, opts: &RunOptions) -> Preset {
    opts.applied_to(preset)
}

/// The stack a preset describes: lightseekd with the preset's controller at its `dt_s`,
/// seeking from its start (a mission is a user's choice to seek; the shipped daemon starts
/// paused, docs/operating.md), the bridge and driver with their shipped defaults, the world of
/// the preset.
///
/// # Errors
/// The preset is not a TB3 or a process refuses its configuration.
pub fn stack_config(preset: &Preset, mission: &MissionOptions) -> Result<StackConfig, MissionError> {
    if !matches!(preset.world.plant, PlantConfig::Tb3 { .. }) {
        return Err(preset
            .invalid("world.plant.kind", "the full stack drives a TB3's wheels: use `tb3`".into())
            .into());
    }
    let motor = mission.motor.or(preset.motor).unwrap_or(MotorKind::Opencr);
    let daemon = DaemonConfig {
        controller: Some(preset.controller.clone()),
        rate_hz: None, // the controller's dt_s is the loop period
        start_mode: StartMode::Seeking,
        ..DaemonConfig::default()
    }
    .validate()
    .map_err(|e| config_error("lightseekd")(e.to_string()))?;
    let bridge = lightseek_motor_bridge::config::Config { mode: motor, ..Default::default() }
        .validate()
        .map_err(|e| config_error("motor-bridge")(e.to_string()))?;
    let driver = lightseek_sensor_driver::config::Settings::validate(
        &lightseek_sensor_driver::config::FileConfig::default(),
        true,
    )
    .map_err(|e| config_error("sensor-driver")(e.to_string()))?;
    let world = World::new(&preset.world).map_err(|e| preset.world_error(e))?;
    let sensor = preset.world.sensor;
    let fake = FakeSensor::new(1.0 / sensor.period_s, 0.0, sensor.seed);
    let world = WorldSettings {
        world,
        motor,
        light: LightSource::Fake(Box::new(fake)),
        faults: mission.faults.clone(),
        duration_s: Some(preset.duration_s),
    };
    Ok(StackConfig { daemon, bridge, driver, world, seed: mission.stack_seed, latency: mission.latency })
}

/// Runs `preset` through the whole stack, handing every tick to `on_tick`.
///
/// # Errors
/// The preset or a configuration is refused, or an emulator failed.
pub fn run_mission(
    preset: &Preset,
    opts: &RunOptions,
    mission: &MissionOptions,
    mut on_tick: impl FnMut(&TickRecord<'_>),
) -> Result<RunResult, MissionError> {
    let preset = prepared(preset, opts);
    let mut stack = Stack::new(stack_config(&preset, mission)?)?;
    let objective = preset.controller.esc.objective;
    let record_every = u64::from(opts.record_every.max(1));
    let mut trace =
        Trace::with_capacity((preset.duration_s / preset.controller.dt_s) as usize / record_every as usize + 2);
    let mut peaks = Peaks::default();
    let mut ticks_seen = 0_u64;
    while let Some(p) = stack.step()? {
        if p != Proc::Daemon {
            continue;
        }
        let Some(daemon) = stack.daemon() else { continue };
        let node = daemon.node();
        if node.ticks() == ticks_seen {
            continue;
        }
        ticks_seen = node.ticks();
        let Some((out, light)) = node.last_tick() else { continue };
        let out: TickOutput = *out;
        let t0 = node.daemon_loop().control().t0_ns();
        let now_ns = out.command.t_tick_ns.saturating_sub(t0);
        let wheels = node.daemon_loop().wheels().copied();
        on_tick(&TickRecord { now_ns, light, wheels, output: out });
        peaks.record(&out);
        if (ticks_seen - 1).is_multiple_of(record_every) {
            let world = stack.world();
            trace.push(trace_row(world.node().world(), objective, &out));
        }
    }
    let (amplitudes, counters) = match stack.daemon() {
        Some(d) => {
            let esc = d.node().daemon_loop().control().esc();
            (esc.amplitudes(), esc.counters())
        }
        None => Default::default(),
    };
    let summary = Summary::compute(&preset, &trace, &peaks, amplitudes, counters);
    Ok(RunResult { design: preset.controller.esc.design, trace, summary })
}
