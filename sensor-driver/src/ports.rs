//! Every I/O the driver's loop does, as one trait: the serial device (open, a read that
//! never waits, close), the two bus topics, and the host's clock for time stamps. The real
//! host implements it on iceoryx2 and a tty (`host::HostPorts`); the deterministic
//! harness on an in-memory port and bus under virtual time.

use std::io;

use lightseek_bus::{Health, LightSample};

use crate::link::OpenPortError;

/// What [`crate::node::DriverNode`] and [`crate::driver::Driver`] ask of their host.
pub trait DriverPorts {
    /// Why a bus record was not delivered.
    type Error: std::fmt::Display;

    /// One attempt to open the device; on success later reads go to it.
    fn open_port(&mut self) -> Result<(), OpenPortError>;

    /// Reads what the open device has, without waiting: `WouldBlock` (or `TimedOut`) when
    /// nothing is there, `Ok(0)` or another error when the device is gone
    /// ([`crate::link::classify_read`]). Never called while no device is open.
    fn read_port(&mut self, buf: &mut [u8]) -> io::Result<usize>;

    /// Closes the device (after a loss, and on shutdown).
    fn close_port(&mut self);

    /// The device path, for logs.
    fn port_name(&self) -> &str;

    /// Publishes one light sample on `<prefix>/light` (the publisher numbers `seq`).
    fn send_sample(&mut self, sample: LightSample) -> Result<(), Self::Error>;

    /// Publishes one health record (the publisher numbers `seq`).
    fn send_health(&mut self, health: Health) -> Result<(), Self::Error>;

    /// The host's clock (CLOCK_MONOTONIC, or virtual ns). Used only for time stamps, never
    /// for decisions: `LightSample::t_read_ns` (right after the read that completed the
    /// line), `LightSample::t_publish_ns` (right before the send) and `Health::t_ns`.
    fn now_ns(&mut self) -> u64;
}
