//! `--stack` and `--latency`, shared by `simulate`, `matrix` and `sweep`: which path runs a
//! scenario (docs/deterministic.md compares them).

use lightseek_harness::stack::LatencyKind;
use lightseek_harness::{StackChoice, runner_for};
use lightseek_sim::{Preset, Runner};

/// The path a scenario runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub(crate) enum StackArg {
    /// Every process's own loop (lightseekd, motor-bridge, sensor-driver, tb3-sim) on the
    /// deterministic harness: the robot's code path, in virtual time.
    #[default]
    Full,
    /// The controller's tick alone around the world (faster; no schedule, bus or devices).
    Bare,
}

/// The latencies a full-stack run draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub(crate) enum LatencyArg {
    /// Fitted to what `lightseek-lab bench` measured on a two-core machine.
    #[default]
    Measured,
    /// None: every hop instantaneous.
    Ideal,
}

/// The flags.
#[derive(Debug, Clone, Copy, clap::Args)]
pub(crate) struct StackArgs {
    /// Which path runs the scenarios: `full` (the processes' loops on the harness) or `bare`
    /// (the tick alone). Point-robot presets always run bare.
    #[arg(long, value_enum, default_value_t = StackArg::Full)]
    pub stack: StackArg,
    /// Latencies of a full-stack run.
    #[arg(long, value_enum, default_value_t = LatencyArg::Measured)]
    pub latency: LatencyArg,
}

impl StackArgs {
    /// The runner for `preset`, telling on stderr when a point robot falls back to the tick.
    pub(crate) fn runner(&self, preset: &Preset) -> Box<dyn Runner> {
        let choice = match self.stack {
            StackArg::Full => StackChoice::Full,
            StackArg::Bare => StackChoice::Bare,
        };
        let latency = match self.latency {
            LatencyArg::Measured => LatencyKind::Measured,
            LatencyArg::Ideal => LatencyKind::Ideal,
        };
        let (runner, fell_back) = runner_for(choice, preset, latency);
        if fell_back {
            eprintln!("{}: a point robot has no wheels for the stack to drive: running the bare tick", preset.name);
        }
        runner
    }
}
