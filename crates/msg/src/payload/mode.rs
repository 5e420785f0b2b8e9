//! `ModeState`: the daemon's operating mode, what put it there, the last request it handled
//! and the manual path's counters (docs/operating.md).

use crate::codes::bus_code;
use crate::decl::*;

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

payload! {
    /// The daemon's operating mode, published on `<prefix>/mode` on every change, after each
    /// request it handles (one record per request, echoing its id) and every [`MODE_PERIOD_NS`] (100 ms, at its ticks); the topic keeps the
    /// last one (history 1), so a tool that connects late sees the mode at once.
    pub struct ModeState as "lightseek::ModeState", 112 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the record was published.
        pub t_ns: u64 ["ns"],
        /// [`OperatingMode`] code.
        pub mode: u32 ["code"],
        /// [`ModeCause`] code: what put the daemon in this mode.
        pub cause: u32 ["code"],
        /// CLOCK_MONOTONIC when the daemon entered this mode.
        pub t_mode_ns: u64 ["ns"],
        /// `request_id` of the last request handled; 0 before the first.
        pub request_id: u64 ["-"],
        /// [`ModeAction`](crate::payload::ModeAction) code of that request.
        pub request_action: u32 ["code"],
        /// [`RequestResult`] code of that request.
        pub request_result: u32 ["code"],
        /// [`CommandSource`](crate::payload::CommandSource) code of that request.
        pub request_source: u32 ["code"],
        /// [`CommandSource`](crate::payload::CommandSource) code of the source holding manual; 0 unless manual.
        pub manual_source: u32 ["code"],
        /// Forward speed the manual path commands now, after the limits; 0 unless manual.
        pub manual_linear_mps: f64 ["m/s"],
        /// Yaw rate the manual path commands now, after the limits; 0 unless manual.
        pub manual_angular_radps: f64 ["rad/s"],
        /// Manual commands accepted since the daemon started (clamped ones included).
        pub manual_accepted: u64 ["-"],
        /// Manual commands refused: unknown source code, non-finite, stale, after a pause until the
        /// teleop side is silent 0.5 s, or from a second sender while one holds manual.
        pub manual_refused: u64 ["-"],
        /// Accepted manual commands that were outside the limits and clamped.
        pub manual_clamped: u64 ["-"],
        /// Times the deadman ended manual (wheels zero, paused).
        pub deadman_stops: u64 ["-"],
        /// Requests handled (any result).
        pub requests: u64 ["-"],
    }
}

impl ModeState {
    /// The mode, `None` when unset or unknown.
    pub const fn operating_mode(&self) -> Option<OperatingMode> {
        OperatingMode::from_code(self.mode)
    }
}
