//! `ManualCommand`: a velocity command from a teleop source (docs/operating.md).

use crate::decl::*;

/// The deadman: the daemon commands zero and pauses when the source holding manual has sent
/// no valid command for this long.
pub const MANUAL_DEADMAN_NS: u64 = 500_000_000;

payload! {
    /// A teleop velocity for the base, on `<prefix>/manual_cmd`. The daemon takes over from the
    /// controller on the first valid one (mode manual; not after a pause until the teleop side
    /// was silent for [`MANUAL_DEADMAN_NS`]; one sender, by its publisher id, at a time), passes it through the same drive limits
    /// and safety chain as the controller's commands (non-finite: refused; outside the limits:
    /// clamped; both counted in [`ModeState`](crate::payload::ModeState)), and commands zero
    /// and pauses when `ModeState`'s source sends nothing for [`MANUAL_DEADMAN_NS`] (0.5 s), so a
    /// source repeats its command (10-20 Hz) for as long as it wants the robot to move.
    pub struct ManualCommand as "lightseek::ManualCommand", 40 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per command, starting at 1 (per publisher).
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the source issued the command; one older than the deadman time
        /// when it arrives is refused.
        pub t_ns: u64 ["ns"],
        /// Forward speed of the base.
        pub linear_mps: f64 ["m/s"],
        /// Yaw rate of the base, counter-clockwise positive.
        pub angular_radps: f64 ["rad/s"],
        /// [`CommandSource`](crate::payload::CommandSource) code of the sender.
        pub source: u32 ["code"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
    }
}

impl ManualCommand {
    /// `linear_mps`, `angular_radps` from `source`, stamped `t_ns`.
    pub const fn new(source: crate::payload::CommandSource, linear_mps: f64, angular_radps: f64, t_ns: u64) -> Self {
        Self { seq: 0, t_ns, linear_mps, angular_radps, source: source.code(), _pad: 0 }
    }
}
