//! `WheelCommand`: the wheel speeds the daemon wants, consumed by the motor bridge.

use crate::decl::*;

flags! {
    /// Condition bits of a [`WheelCommand`] (same bit positions as the low bits of
    /// [`TelemetryFlags`](crate::payload::TelemetryFlags), so the daemon can copy them).
    CommandFlags {
        /// The light input was stale or missing this tick; the command is zero.
        STALE_INPUT = 0;
        /// The estimator/filters were reset this tick (NaN, divergence or device reset).
        FILTER_RESET = 1;
        /// The planar velocity was scaled down (direction kept) to respect wheel limits.
        SATURATED = 2;
        /// The daemon is deliberately commanding zero (stopped, stopping or not yet started).
        STOPPED = 3;
    }
}

payload! {
    /// Wheel speed command for one control tick.
    ///
    /// `left_radps`/`right_radps` and `linear_mps`/`angular_radps` are the same motion, both
    /// computed with the publisher's geometry: the bridge sends the XL430 pair the wheel speeds
    /// and the OpenCR the twist, and never converts one into the other.
    pub struct WheelCommand as "lightseek::WheelCommand", 72 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per command, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the command was published.
        pub t_ns: u64 ["ns"],
        /// `t_read_ns` of the [`LightSample`](crate::payload::LightSample) this command was
        /// computed from; 0 if none (e.g. stale input), for sensor-to-wheel latency.
        pub t_sample_ns: u64 ["ns"],
        /// CLOCK_MONOTONIC at the (absolute) start of the tick that produced this command.
        pub t_tick_ns: u64 ["ns"],
        /// Left wheel angular speed, positive drives the robot forward.
        pub left_radps: f64 ["rad/s"],
        /// Right wheel angular speed, positive drives the robot forward.
        pub right_radps: f64 ["rad/s"],
        /// Forward speed of the base.
        pub linear_mps: f64 ["m/s"],
        /// Yaw rate of the base, counter-clockwise positive.
        pub angular_radps: f64 ["rad/s"],
        /// [`CommandFlags`].
        pub flags: CommandFlags ["bits"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
    }
}

impl WheelCommand {
    /// True if both wheel speeds are exactly zero.
    pub fn is_zero_speed(&self) -> bool {
        self.left_radps == 0.0 && self.right_radps == 0.0
    }
}
