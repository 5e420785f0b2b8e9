//! `WheelCommand`: the wheel speeds the daemon wants, consumed by the motor bridge.

use iceoryx2::prelude::ZeroCopySend;

use crate::flags::bus_flags;
use crate::layout::{FieldLayout, PayloadLayout};

bus_flags! {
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

/// Wheel speed command for one control tick.
///
/// `left_radps`/`right_radps` and `linear_mps`/`angular_radps` are the same motion, both
/// computed with the publisher's geometry: the bridge sends the XL430 pair the wheel speeds
/// and the OpenCR the twist, and never converts one into the other.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::WheelCommand")]
pub struct WheelCommand {
    /// Publisher sequence number, +1 per command, starting at 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when the command was published.
    pub t_ns: u64,
    /// `t_read_ns` of the [`LightSample`](crate::payload::LightSample) this command was
    /// computed from; 0 if none (e.g. stale input), for sensor-to-wheel latency.
    pub t_sample_ns: u64,
    /// CLOCK_MONOTONIC at the (absolute) start of the tick that produced this command.
    pub t_tick_ns: u64,
    /// Left wheel angular speed, positive drives the robot forward.
    pub left_radps: f64,
    /// Right wheel angular speed, positive drives the robot forward.
    pub right_radps: f64,
    /// Forward speed of the base.
    pub linear_mps: f64,
    /// Yaw rate of the base, counter-clockwise positive.
    pub angular_radps: f64,
    /// [`CommandFlags`].
    pub flags: CommandFlags,
    /// Explicit padding to the 8-byte alignment; always 0.
    pub _pad: u32,
}

const _: () = assert!(core::mem::size_of::<WheelCommand>() == 72);
const _: () = assert!(core::mem::align_of::<WheelCommand>() == 8);
const _: () = assert!(WheelCommand::LAYOUT.is_dense());
const _: () = assert!(WheelCommand::LAYOUT.size == core::mem::size_of::<WheelCommand>());

impl WheelCommand {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::WheelCommand";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 72,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("t_sample_ns", 16, 8, "uint64_t", "ns"),
            FieldLayout::new("t_tick_ns", 24, 8, "uint64_t", "ns"),
            FieldLayout::new("left_radps", 32, 8, "double", "rad/s"),
            FieldLayout::new("right_radps", 40, 8, "double", "rad/s"),
            FieldLayout::new("linear_mps", 48, 8, "double", "m/s"),
            FieldLayout::new("angular_radps", 56, 8, "double", "rad/s"),
            FieldLayout::new("flags", 64, 4, "uint32_t", "bits"),
            FieldLayout::new("_pad", 68, 4, "uint32_t", "-"),
        ],
    };

    /// All fields zero: a zero-speed command with no flags.
    pub const fn zeroed() -> Self {
        Self {
            seq: 0,
            t_ns: 0,
            t_sample_ns: 0,
            t_tick_ns: 0,
            left_radps: 0.0,
            right_radps: 0.0,
            linear_mps: 0.0,
            angular_radps: 0.0,
            flags: CommandFlags::NONE,
            _pad: 0,
        }
    }

    /// True if both wheel speeds are exactly zero.
    pub fn is_zero_speed(&self) -> bool {
        self.left_radps == 0.0 && self.right_radps == 0.0
    }
}

impl Default for WheelCommand {
    fn default() -> Self {
        Self::zeroed()
    }
}
