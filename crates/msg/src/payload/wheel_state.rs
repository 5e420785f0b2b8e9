//! `WheelState`: wheel odometry and bridge status, published by the motor bridge.

use crate::decl::*;

flags! {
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

payload! {
    /// Wheel encoder and speed readback, one per bridge cycle.
    pub struct WheelState as "lightseek::WheelState", 64 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per state, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the encoder values were read back.
        pub t_ns: u64 ["ns"],
        /// Left wheel present position in encoder ticks (Dynamixel: 4096 per revolution); wraps,
        /// so difference consecutive values with `wrapping_sub`.
        pub left_ticks: i32 ["ticks"],
        /// Right wheel present position in encoder ticks, as `left_ticks`.
        pub right_ticks: i32 ["ticks"],
        /// Left wheel measured angular speed, positive drives the robot forward.
        pub left_radps: f64 ["rad/s"],
        /// Right wheel measured angular speed, positive drives the robot forward.
        pub right_radps: f64 ["rad/s"],
        /// [`WheelStateFlags`].
        pub flags: WheelStateFlags ["bits"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
        /// CLOCK_MONOTONIC when the bytes of command `cmd_seq_applied` were first written to the
        /// device (re-sends keep it); 0 if none yet. With the command's `t_sample_ns` this gives sensor-to-wheel latency.
        pub t_cmd_written_ns: u64 ["ns"],
        /// `seq` of the last [`WheelCommand`](crate::payload::WheelCommand) applied; 0 if none.
        pub cmd_seq_applied: u64 ["-"],
    }
}
