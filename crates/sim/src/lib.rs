//! Offline closed-loop simulation of the lightseek controller: presets, single runs,
//! metrics, traces, plots, and parallel parameter sweeps. No processes, no real time.

pub mod metrics;
#[cfg(feature = "plot")]
pub mod plot;
pub mod preset;
pub mod run;
#[cfg(feature = "sweep")]
pub mod sweep;
pub mod trace;

pub use metrics::Summary;
pub use preset::{PlantConfig, Preset, PresetError};
pub use run::{RunOptions, RunResult, run};
pub use trace::{Trace, TraceRow};
