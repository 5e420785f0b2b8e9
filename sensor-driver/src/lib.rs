//! The sensor driver: serial lines from the light-sensor microcontroller in, `LightSample`s
//! on the lightseek bus out. The binary (`main.rs`) only hands [`app::SensorDriver`] to the
//! runtime's process skeleton; everything else lives here so the reconnect logic and the
//! sample mapping can be tested without a serial port.

pub mod app;
pub mod backoff;
pub mod bus;
pub mod cli;
pub mod config;
pub mod driver;
pub mod error;
pub mod health;
pub mod link;
pub mod sink;
pub mod stream;
