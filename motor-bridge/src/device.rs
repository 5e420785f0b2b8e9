//! The motor-device interface the loop drives: the OpenCR board and the XL430 pair each
//! implement it over a [`Link`], so the loop does not care which is plugged in.

use crate::command::Drive;
use crate::link::{Link, LinkError, LinkStats};
use crate::transport::Transport;

/// Encoder and speed readback of both wheels, "forward positive".
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Readback {
    /// Left encoder, 4096 ticks per revolution.
    pub left_ticks: i32,
    /// Right encoder, 4096 ticks per revolution.
    pub right_ticks: i32,
    /// Left wheel speed.
    pub left_radps: f64,
    /// Right wheel speed.
    pub right_radps: f64,
}

/// The battery as a device reports it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BatteryReading {
    /// Voltage (about 0 on USB power alone).
    pub voltage_v: f64,
    /// The device's own charge estimate, 0..100.
    pub charge_percent: f64,
}

/// Why the device could not be brought up.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// Something answers, but it is not the device this mode drives.
    #[error("device id {id} has model number {found:#06x}, expected {expected:#06x}")]
    WrongModel {
        /// The id that answered.
        id: u8,
        /// Its model number.
        found: u16,
        /// The model number of the configured device.
        expected: u16,
    },
    /// The setup transactions failed.
    #[error(transparent)]
    Link(#[from] LinkError),
}

/// One motor path on a serial link (transport `T`).
pub trait MotorDevice<T: Transport> {
    /// Identifies and sets up the device; after a reconnect the zero goes out first.
    ///
    /// # Errors
    /// [`ConnectError::WrongModel`] for another device, [`ConnectError::Link`] when a setup
    /// transaction fails.
    fn connect(&mut self, reconnect: bool) -> Result<(), ConnectError>;

    /// Writes one (already safe) command; the command is the last instruction it sends, so
    /// [`Link::last_write_ns`] is when it went out.
    ///
    /// # Errors
    /// The failed transaction.
    fn write_command(&mut self, drive: &Drive) -> Result<(), LinkError>;

    /// Periodic upkeep at `now_ns` (the OpenCR heartbeat, the XL430 bus-watchdog check, at
    /// once when the last cycle failed).
    ///
    /// # Errors
    /// The failed transaction.
    fn service(&mut self, now_ns: u64, after_failure: bool) -> Result<(), LinkError>;

    /// Present speed and position of both wheels.
    ///
    /// # Errors
    /// The failed transaction.
    fn read_state(&mut self) -> Result<Readback, LinkError>;

    /// The battery, where the device has a register for it (the OpenCR); `None` for one
    /// without (the XL430 pair, powered from the OpenCR or a supply the bridge cannot see).
    ///
    /// # Errors
    /// The failed transaction.
    fn read_battery(&mut self) -> Option<Result<BatteryReading, LinkError>> {
        None
    }

    /// Zero, then torque off; every step is attempted.
    ///
    /// # Errors
    /// The first failed step.
    fn stop(&mut self) -> Result<(), LinkError>;

    /// The link, for its counters and write times.
    fn link(&self) -> &Link<T>;

    /// The link, to close or replace its transport.
    fn link_mut(&mut self) -> &mut Link<T>;

    /// The link's counters.
    fn stats(&self) -> LinkStats {
        self.link().stats()
    }
}
