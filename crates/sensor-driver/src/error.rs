//! Why the driver process stops with a failure, and which exit code each reason gets.

use lightseek_runtime::{Exit, ExitReason};

use crate::link::OpenPortError;
use lightseek_bus::BusOpenError;

/// A failure that ends the driver. Config errors end it earlier, in the runtime's skeleton.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The bus could not be opened: exit 4.
    #[error(transparent)]
    Bus(#[from] BusOpenError),
    /// The serial port could not be opened at startup (without `--wait-for-port`): exit 3.
    #[error(transparent)]
    Device(#[from] OpenPortError),
}

impl ExitReason for RunError {
    fn exit(&self) -> Exit {
        match self {
            RunError::Bus(_) => Exit::Bus,
            RunError::Device(_) => Exit::Device,
        }
    }
}
