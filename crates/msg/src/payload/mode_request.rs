//! `ModeRequest`: ask the daemon to start, pause or resume seeking (docs/operating.md).

use crate::codes::bus_code;
use crate::decl::*;

bus_code! {
    /// What a [`ModeRequest`] asks for (the `action` field).
    ModeAction {
        /// Seek with a fresh estimator, from any mode (while seeking: restart the seek).
        Start = 1, "start";
        /// Wheels zero and hold, from any mode; manual commands refused until the teleop is silent 0.5 s.
        Pause = 2, "pause";
        /// Seek again after a pause or manual drive (a fresh estimator); unchanged while seeking or found.
        Resume = 3, "resume";
    }
}

bus_code! {
    /// Who sent a request or a manual command (the `source` fields).
    CommandSource {
        /// `lightseek seek` and other local tools.
        Cli = 1, "cli";
        /// The ROS 2 process (`/cmd_vel`, the start/pause services).
        Ros2 = 2, "ros2";
        /// Tests and the deterministic harness.
        Test = 3, "test";
    }
}

payload! {
    /// A request to the daemon, on `<prefix>/mode_request`. Several local processes may publish
    /// (the topic allows [`crate::qos::MODE_REQUEST`]'s publishers); the daemon handles each in
    /// arrival order at its next tick and echoes each `request_id` with its result in a
    /// [`ModeState`](crate::payload::ModeState) of its own, published right after it handled
    /// that request, which is how a requester learns the outcome.
    pub struct ModeRequest as "lightseek::ModeRequest", 32 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per request, starting at 1 (per publisher).
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the request was sent.
        pub t_ns: u64 ["ns"],
        /// Chosen by the requester, not 0, distinct across requesters (e.g. pid << 32 | n): the
        /// daemon echoes it in `ModeState::request_id`.
        pub request_id: u64 ["-"],
        /// [`ModeAction`] code.
        pub action: u32 ["code"],
        /// [`CommandSource`] code of the requester.
        pub source: u32 ["code"],
    }
}

impl ModeRequest {
    /// A request for `action` from `source` with id `request_id`, stamped `t_ns`.
    pub const fn new(action: ModeAction, source: CommandSource, request_id: u64, t_ns: u64) -> Self {
        Self { seq: 0, t_ns, request_id, action: action.code(), source: source.code() }
    }
}
