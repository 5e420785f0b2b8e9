//! The one control tick and the controller's config: what `lightseekd`, the offline simulator
//! and anything later (replay) run, so the robot and the simulator share the same input
//! handling (reset on a device restart, stale and frozen input, stop on stale, filter faults,
//! saturation).
//!
//! - [`config`]: the `[controller]` section, [`ControllerConfig`] and the only way to a
//!   [`ValidControllerConfig`];
//! - [`reading`]: the tick's inputs, [`LightReading`] and [`WheelReading`], and their
//!   conversions from the bus's payloads;
//! - [`tick`]: [`Control::tick`], the readings since the last tick in, command and telemetry out;
//! - [`presets`]: the shipped presets and a loader for their `[controller]`.
//!
//! Pure: no clock (time is a parameter), no allocation per tick, no I/O except reading a
//! preset file at configuration time.

pub mod config;
pub mod presets;
pub mod reading;
pub mod tick;
pub mod track;

pub use config::{ControllerConfig, DriveConfig, ValidControllerConfig, seconds_to_ns};
pub use presets::PresetError;
pub use reading::{LightReading, Neighbour, WheelReading};
pub use tick::{Control, ControlCounters, PlanarDemand, SharedEstimate, TickOutput};
