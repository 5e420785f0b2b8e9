//! The host side of lightseek's devices, as the processes' sans-IO nodes see them, with no
//! I/O and no clock: time is a parameter (`now_ns`, any monotonic clock).
//!
//! - [`backoff`]: the one reconnect policy, [`Backoff`]: a lost device is retried after a
//!   first delay that doubles after every failed attempt, up to a cap, and starts over once
//!   the device works again (the sensor-driver's light port, the motor-bridge's wheel port).

pub mod backoff;

pub use backoff::Backoff;
