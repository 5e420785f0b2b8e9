//! Where samples and health records go: the bus publishers' interface ([`crate::bus::BusPorts`]),
//! which the real host's [`crate::ports::DriverPorts`] forwards to.

use lightseek_bus::{Health, LightSample};

/// Output of the driver. Implementations set `seq` themselves.
pub trait Sink {
    /// Why a record was not delivered.
    type Error: std::fmt::Display;
    /// Publishes one light sample.
    fn sample(&mut self, sample: LightSample) -> Result<(), Self::Error>;
    /// Publishes one health record.
    fn health(&mut self, health: Health) -> Result<(), Self::Error>;
}
