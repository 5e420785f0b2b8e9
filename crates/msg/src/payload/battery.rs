//! `Battery`: the OpenCR's battery reading, from the motor bridge (docs/ros2.md).

use crate::decl::*;

/// How often the motor bridge reads the battery and publishes it (the voltage moves over
/// minutes; one extra read per second costs the motor link nothing measurable).
pub const BATTERY_PERIOD_NS: u64 = 1_000_000_000;

payload! {
    /// The OpenCR's battery, on `<prefix>/battery`, published by the motor bridge about once a
    /// second while it drives an OpenCR (an XL430 pair has no battery register, so nothing is
    /// published then). The board's own registers: `battery_voltage` (42, V x 100) and
    /// `battery_percentage` (46, % x 100, the firmware's estimate from the voltage).
    pub struct Battery as "lightseek::Battery", 32 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the registers were read.
        pub t_ns: u64 ["ns"],
        /// Battery voltage.
        pub voltage_v: f64 ["V"],
        /// The board's charge estimate, clamped to 0..100 by the motor bridge (the firmware's own
        /// mapping of 10.5-12.3 V to 0-100 does not clamp).
        pub charge_percent: f64 ["%"],
    }
}
