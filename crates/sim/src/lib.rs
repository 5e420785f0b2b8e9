//! Offline closed-loop simulation of the lightseek controller: presets (a controller config
//! plus a world), single runs of the robot's own control tick around the simulated world,
//! metrics, traces, plots, and parallel parameter sweeps. No processes, no real time.

pub mod metrics;
#[cfg(feature = "plot")]
pub mod plot;
pub mod preset;
pub mod run;
#[cfg(feature = "sweep")]
pub mod sweep;
pub mod trace;

pub use metrics::{Peaks, Summary};
pub use preset::{Preset, PresetError};
pub use run::{RunOptions, RunResult, TickRecord, run, run_with};
pub use trace::{Trace, TraceRow};
