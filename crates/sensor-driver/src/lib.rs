//! The sensor driver: serial lines from the light-sensor microcontroller in, `LightSample`s
//! on the lightseek bus out. The binary (`main.rs`) only hands [`app::SensorDriver`] to the
//! runtime's process skeleton; everything else lives here so the reconnect logic and the
//! sample mapping can be tested without a serial port. The loop is [`node::DriverNode`], a
//! sans-IO state machine over [`ports::DriverPorts`]: `app.rs` hosts it on the real clock,
//! a tty and iceoryx2 (`host::HostPorts`, private: only `app` uses it), the deterministic harness on virtual time.

pub mod app;
pub mod bus;
pub mod cli;
pub mod config;
pub mod driver;
pub mod error;
pub mod health;
mod host;
pub mod link;
pub mod node;
pub mod ports;
pub mod sink;
pub mod stream;
