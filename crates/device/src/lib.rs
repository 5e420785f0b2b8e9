//! The host side of lightseek's devices, as the processes' sans-IO nodes see them, with no
//! I/O and no clock: time is a parameter (`now_ns`, any monotonic clock).
//!
//! - [`wheel`]: [`WheelDrive`], what the motor-bridge's loop needs of a wheel drive (write
//!   a safe [`Drive`], upkeep, read both wheels and the battery back, stop), implemented by
//!   the OpenCR and XL430-pair drivers; the emulated devices are reached through those same
//!   drivers;
//! - [`light`]: [`LightPort`], what the sensor-driver's loop needs of a light sensor's port
//!   (open, a read that never waits, close), implemented by the serial port and by the
//!   deterministic harness's light line to the emulated board;
//! - [`backoff`]: the one reconnect policy, [`Backoff`]: a lost device is retried after a
//!   first delay that doubles after every failed attempt, up to a cap, and starts over once
//!   the device works again (the sensor-driver's light port, the motor-bridge's wheel port).

pub mod backoff;
pub mod light;
pub mod wheel;

pub use backoff::Backoff;
pub use light::LightPort;
pub use wheel::{BatteryReading, ConnectError, Drive, Readback, WheelDrive};
