//! Offline closed-loop simulation of the lightseek controller: presets (a controller config
//! plus a world), single runs of the robot's own control tick around the simulated world,
//! metrics, traces, plots, parallel parameter sweeps and the evaluation matrix. No processes, no real time.

#[cfg(all(feature = "plot", feature = "sweep"))]
pub mod direction_plot;
#[cfg(feature = "sweep")]
pub mod matrix;
#[cfg(all(feature = "plot", feature = "sweep"))]
pub mod matrix_plot;
pub mod metrics;
#[cfg(feature = "plot")]
pub mod plot;
pub mod preset;
pub mod run;
pub mod runner;
#[cfg(feature = "sweep")]
pub mod sweep;
pub mod trace;

pub use metrics::{Peaks, Summary};
pub use preset::{Preset, PresetError};
pub use run::{RunOptions, RunResult, TickRecord, run, run_with};
pub use runner::{BareTick, Runner};
pub use trace::{Trace, TraceRow};
