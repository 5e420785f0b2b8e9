//! `lightseek-msg`: every lightseek bus payload, each declared once.
//!
//! One `payload!` declaration per payload (in [`payload`]) gives the `#[repr(C)]` struct, its
//! byte layout table ([`layout`], what docs/bus.md mirrors), `zeroed()`/`Default`, and the
//! compile-time checks of its size, alignment and density; with feature `serde` its
//! Serialize/Deserialize (the recorder's JSON: flag words as `u32`, non-finite doubles as the
//! strings `"NaN"`, `"inf"`, `"-inf"`), with feature `iceoryx2` iceoryx2's `ZeroCopySend` and
//! `#[type_name]`. Flag words are `bitflags` types. No I/O, no transport, `no_std`: the
//! control law, the simulator and the fuzz targets use the payloads without linking iceoryx2;
//! `lightseek-bus` carries them.

#![cfg_attr(not(test), no_std)]

mod codes;
mod decl;
pub mod field;
pub mod layout;
pub mod payload;
pub mod time;

pub use payload::{
    ALL_LAYOUTS, BATTERY_PERIOD_NS, Battery, CommandFlags, CommandSource, EscTelemetry, EstimateFlags, FleetPeer,
    GradientEstimate, GroundTruth, HEALTH_COUNTERS, HEALTH_SILENCE_NS, Health, HealthState, LightFlags, LightSample,
    MANUAL_DEADMAN_NS, MODE_PERIOD_NS, ManualCommand, ModeAction, ModeCause, ModeRequest, ModeState, OperatingMode,
    PeerFlags, ProcessKind, RequestResult, TelemetryFlags, WheelCommand, WheelState, WheelStateFlags, counters, fault,
};
