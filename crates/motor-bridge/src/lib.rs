//! `motor-bridge`: WheelCommand in, Dynamixel Protocol 2.0 out, WheelState back.
//!
//! - [`config`]: TOML + CLI settings, validated with the offending key named;
//! - [`command`]: the command watchdog and clamping (pure);
//! - [`transport`]: the serial port (and an in-memory device for unit tests);
//! - [`link`]: one bounded transaction at a time, failures classified and counted;
//! - [`opencr`], [`xl430`]: the two motor paths, each a [`WheelDrive`] (the host-side wheel
//!   drive trait of `lightseek-device`, which the loop drives); [`driver`]: the one that
//!   the configured [`MotorKind`](lightseek_tb3::MotorKind) names;
//! - [`health`]: the Health record's counters and state;
//! - [`node`]: the loop as a sans-IO state machine (every timing decision: cycles, watchdog,
//!   dead-node scan, startup checks, reconnect backoff), driven through [`ports`] (its
//!   non-blocking I/O), with the device side of a cycle in `cycle`;
//! - [`bridge`]: the real host: iceoryx2, the serial port and CLOCK_MONOTONIC around the node;
//! - [`process`]: the command line and the runtime's process skeleton around the loop.

pub mod bridge;
pub mod command;
pub mod config;
mod cycle;
pub mod driver;
pub mod health;
pub mod link;
pub mod node;
pub mod opencr;
pub mod ports;
pub mod process;
pub mod spin;
pub mod transport;
pub mod xl430;

pub use driver::driver;
pub use lightseek_device::WheelDrive;
pub use node::{BridgeNode, Step};
pub use ports::BridgePorts;
pub use transport::Transport;
