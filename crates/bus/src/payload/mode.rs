//! `ModeState`: the daemon's operating mode, what put it there, the last request it handled
//! and the manual path's counters (docs/operating.md).

use iceoryx2::prelude::ZeroCopySend;

use crate::codes::bus_code;
use crate::layout::{FieldLayout, PayloadLayout};

bus_code! {
    /// The daemon's operating mode (the `mode` field).
    OperatingMode {
        /// Wheels commanded zero; the controller does not run. The shipped start mode.
        Paused = 1, "paused";
        /// The controller seeks the light and drives the wheels.
        Seeking = 2, "seeking";
        /// A teleop source drives the wheels through the same limits; zero 0.5 s after its last command.
        Manual = 3, "manual";
        /// Seeking, and the controller has found the source: standing still at it.
        Found = 4, "found";
    }
}

bus_code! {
    /// What put the daemon in its current mode (the `cause` field).
    ModeCause {
        /// The configured start mode, at the daemon's start.
        Boot = 1, "boot";
        /// A [`ModeRequest`](crate::payload::ModeRequest).
        Request = 2, "request";
        /// A manual command took over.
        ManualCommand = 3, "manual_command";
        /// The manual source fell silent for the deadman time: wheels zero, paused.
        Deadman = 4, "deadman";
        /// The controller found the source (seeking to found).
        SourceFound = 5, "source_found";
        /// The controller left the found state by itself (the light changed: found to seeking).
        SourceLost = 6, "source_lost";
    }
}

bus_code! {
    /// What the daemon did with the last request (the `request_result` field).
    RequestResult {
        /// The request changed the mode (or restarted the seek).
        Accepted = 1, "accepted";
        /// The daemon was already where the request asks (e.g. resume while seeking).
        Unchanged = 2, "unchanged";
        /// The request was refused (unknown action, id 0).
        Refused = 3, "refused";
    }
}

/// The period of the daemon's [`ModeState`] records while nothing changes (10 Hz, at its ticks).
pub const MODE_PERIOD_NS: u64 = 100_000_000;

/// The daemon's operating mode, published on `<prefix>/mode` on every change, after each
/// request it handles (one record per request, echoing its id) and every [`MODE_PERIOD_NS`] (100 ms, at its ticks); the topic keeps the
/// last one (history 1), so a tool that connects late sees the mode at once.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::ModeState")]
pub struct ModeState {
    /// Publisher sequence number, +1 per record, starting at 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when the record was published.
    pub t_ns: u64,
    /// [`OperatingMode`] code.
    pub mode: u32,
    /// [`ModeCause`] code: what put the daemon in this mode.
    pub cause: u32,
    /// CLOCK_MONOTONIC when the daemon entered this mode.
    pub t_mode_ns: u64,
    /// `request_id` of the last request handled; 0 before the first.
    pub request_id: u64,
    /// [`ModeAction`](crate::payload::ModeAction) code of that request.
    pub request_action: u32,
    /// [`RequestResult`] code of that request.
    pub request_result: u32,
    /// [`CommandSource`](crate::payload::CommandSource) code of that request.
    pub request_source: u32,
    /// [`CommandSource`](crate::payload::CommandSource) code of the source holding manual; 0 unless manual.
    pub manual_source: u32,
    /// Forward speed the manual path commands now, after the limits; 0 unless manual.
    pub manual_linear_mps: f64,
    /// Yaw rate the manual path commands now, after the limits; 0 unless manual.
    pub manual_angular_radps: f64,
    /// Manual commands accepted since the daemon started (clamped ones included).
    pub manual_accepted: u64,
    /// Manual commands refused: unknown source code, non-finite, stale, after a pause until the
    /// teleop side is silent 0.5 s, or from a second sender while one holds manual.
    pub manual_refused: u64,
    /// Accepted manual commands that were outside the limits and clamped.
    pub manual_clamped: u64,
    /// Times the deadman ended manual (wheels zero, paused).
    pub deadman_stops: u64,
    /// Requests handled (any result).
    pub requests: u64,
}

const _: () = assert!(core::mem::size_of::<ModeState>() == 112);
const _: () = assert!(core::mem::align_of::<ModeState>() == 8);
const _: () = assert!(ModeState::LAYOUT.is_dense());
const _: () = assert!(ModeState::LAYOUT.size == core::mem::size_of::<ModeState>());

impl ModeState {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::ModeState";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 112,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("mode", 16, 4, "uint32_t", "code"),
            FieldLayout::new("cause", 20, 4, "uint32_t", "code"),
            FieldLayout::new("t_mode_ns", 24, 8, "uint64_t", "ns"),
            FieldLayout::new("request_id", 32, 8, "uint64_t", "-"),
            FieldLayout::new("request_action", 40, 4, "uint32_t", "code"),
            FieldLayout::new("request_result", 44, 4, "uint32_t", "code"),
            FieldLayout::new("request_source", 48, 4, "uint32_t", "code"),
            FieldLayout::new("manual_source", 52, 4, "uint32_t", "code"),
            FieldLayout::new("manual_linear_mps", 56, 8, "double", "m/s"),
            FieldLayout::new("manual_angular_radps", 64, 8, "double", "rad/s"),
            FieldLayout::new("manual_accepted", 72, 8, "uint64_t", "-"),
            FieldLayout::new("manual_refused", 80, 8, "uint64_t", "-"),
            FieldLayout::new("manual_clamped", 88, 8, "uint64_t", "-"),
            FieldLayout::new("deadman_stops", 96, 8, "uint64_t", "-"),
            FieldLayout::new("requests", 104, 8, "uint64_t", "-"),
        ],
    };

    /// All fields zero (mode unset).
    pub const fn zeroed() -> Self {
        Self {
            seq: 0,
            t_ns: 0,
            mode: 0,
            cause: 0,
            t_mode_ns: 0,
            request_id: 0,
            request_action: 0,
            request_result: 0,
            request_source: 0,
            manual_source: 0,
            manual_linear_mps: 0.0,
            manual_angular_radps: 0.0,
            manual_accepted: 0,
            manual_refused: 0,
            manual_clamped: 0,
            deadman_stops: 0,
            requests: 0,
        }
    }

    /// The mode, `None` when unset or unknown.
    pub const fn operating_mode(&self) -> Option<OperatingMode> {
        OperatingMode::from_code(self.mode)
    }
}

impl Default for ModeState {
    fn default() -> Self {
        Self::zeroed()
    }
}
