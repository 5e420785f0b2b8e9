//! `WheelState`: wheel odometry and bridge status, published by the motor bridge.

use iceoryx2::prelude::ZeroCopySend;

use crate::flags::bus_flags;
use crate::layout::{FieldLayout, PayloadLayout};

bus_flags! {
    /// Condition bits of a [`WheelState`].
    WheelStateFlags {
        /// The bridge zeroed the wheels because no fresh command arrived in time.
        WATCHDOG_ZEROED = 0;
        /// The last device transaction failed (serial, CRC, timeout or a hardware error bit).
        DEVICE_ERROR = 1;
        /// Wheel torque is off: the bridge's last state, after its shutdown sequence.
        TORQUE_OFF = 2;
    }
}

/// Wheel encoder and speed readback, one per bridge cycle.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::WheelState")]
pub struct WheelState {
    /// Publisher sequence number, +1 per state, starting at 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when the encoder values were read back.
    pub t_ns: u64,
    /// Left wheel present position in encoder ticks (Dynamixel: 4096 per revolution); wraps,
    /// so difference consecutive values with `wrapping_sub`.
    pub left_ticks: i32,
    /// Right wheel present position in encoder ticks, as `left_ticks`.
    pub right_ticks: i32,
    /// Left wheel measured angular speed, positive drives the robot forward.
    pub left_radps: f64,
    /// Right wheel measured angular speed, positive drives the robot forward.
    pub right_radps: f64,
    /// [`WheelStateFlags`].
    pub flags: WheelStateFlags,
    /// Explicit padding to the 8-byte alignment; always 0.
    pub _pad: u32,
    /// CLOCK_MONOTONIC when the bytes of command `cmd_seq_applied` were first written to the
    /// device (re-sends keep it); 0 if none yet. With the command's `t_sample_ns` this gives sensor-to-wheel latency.
    pub t_cmd_written_ns: u64,
    /// `seq` of the last [`WheelCommand`](crate::payload::WheelCommand) applied; 0 if none.
    pub cmd_seq_applied: u64,
}

const _: () = assert!(core::mem::size_of::<WheelState>() == 64);
const _: () = assert!(core::mem::align_of::<WheelState>() == 8);
const _: () = assert!(WheelState::LAYOUT.is_dense());
const _: () = assert!(WheelState::LAYOUT.size == core::mem::size_of::<WheelState>());

impl WheelState {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::WheelState";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 64,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("left_ticks", 16, 4, "int32_t", "ticks"),
            FieldLayout::new("right_ticks", 20, 4, "int32_t", "ticks"),
            FieldLayout::new("left_radps", 24, 8, "double", "rad/s"),
            FieldLayout::new("right_radps", 32, 8, "double", "rad/s"),
            FieldLayout::new("flags", 40, 4, "uint32_t", "bits"),
            FieldLayout::new("_pad", 44, 4, "uint32_t", "-"),
            FieldLayout::new("t_cmd_written_ns", 48, 8, "uint64_t", "ns"),
            FieldLayout::new("cmd_seq_applied", 56, 8, "uint64_t", "-"),
        ],
    };

    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            seq: 0,
            t_ns: 0,
            left_ticks: 0,
            right_ticks: 0,
            left_radps: 0.0,
            right_radps: 0.0,
            flags: WheelStateFlags::NONE,
            _pad: 0,
            t_cmd_written_ns: 0,
            cmd_seq_applied: 0,
        }
    }
}

impl Default for WheelState {
    fn default() -> Self {
        Self::zeroed()
    }
}
