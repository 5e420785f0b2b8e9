//! Every I/O the driver's loop does, as one trait: the light sensor's port (a
//! [`LightPort`]: open, a read that never waits, close), the two bus topics, and the host's
//! clock for time stamps. The real host implements it on iceoryx2 and a tty
//! (`host::HostPorts`, its port [`crate::link::Link`]); the deterministic harness on an
//! in-memory port and bus under virtual time.

use lightseek_bus::{Health, LightSample};
use lightseek_device::LightPort;

use crate::link::OpenPortError;

/// What [`crate::node::DriverNode`] and [`crate::driver::Driver`] ask of their host.
pub trait DriverPorts {
    /// Why a bus record was not delivered.
    type Error: std::fmt::Display;
    /// The light sensor's port. Its reads sort as [`crate::link::classify_read`] says.
    type Light: LightPort<OpenError = OpenPortError>;

    /// The port (opened, read and closed by the driver alone).
    fn light_port(&mut self) -> &mut Self::Light;

    /// Publishes one light sample on `<prefix>/light` (the publisher numbers `seq`).
    fn send_sample(&mut self, sample: LightSample) -> Result<(), Self::Error>;

    /// Publishes one health record (the publisher numbers `seq`).
    fn send_health(&mut self, health: Health) -> Result<(), Self::Error>;

    /// The host's clock (CLOCK_MONOTONIC, or virtual ns). Used only for time stamps, never
    /// for decisions: `LightSample::t_read_ns` (right after the read that completed the
    /// line), `LightSample::t_publish_ns` (right before the send) and `Health::t_ns`.
    fn now_ns(&mut self) -> u64;
}
