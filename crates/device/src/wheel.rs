//! A wheel drive as the motor-bridge's loop drives it: write one safe command, keep the
//! device's own watchdog fed, read both wheels back (and the battery where there is one),
//! and stop. The OpenCR board and the XL430 pair each implement it over their Dynamixel
//! link (`lightseek_motor_bridge::opencr`, `lightseek_motor_bridge::xl430`); how the bytes travel (a serial
//! port, an in-memory line to an emulated device) is the implementation's business, not
//! the trait's.

use lightseek_tb3::{Twist, WheelSpeeds};

/// A command that is safe to send: finite and within the limits. `twist` and `wheels` are
/// the same motion; the OpenCR gets the twist, the XL430 pair the wheel speeds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Drive {
    /// Body twist (the OpenCR path).
    pub twist: Twist,
    /// Wheel speeds, forward positive (the XL430 path).
    pub wheels: WheelSpeeds,
}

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

/// Why the device could not be brought up; `E` is the drive's transaction error.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError<E> {
    /// Something answers, but it is not the device this drive drives.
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
    Link(#[from] E),
}

/// One wheel drive. Time is a parameter; nothing here says how the device is reached.
pub trait WheelDrive {
    /// Why a transaction failed.
    type Error;

    /// Identifies and sets up the device; after a reconnect the zero goes out first.
    ///
    /// # Errors
    /// [`ConnectError::WrongModel`] for another device, [`ConnectError::Link`] when a setup
    /// transaction fails.
    fn connect(&mut self, reconnect: bool) -> Result<(), ConnectError<Self::Error>>;

    /// Writes one (already safe) command; returns when it went out, on the drive's clock
    /// (the command is the last instruction it sends).
    ///
    /// # Errors
    /// The failed transaction.
    fn write_command(&mut self, drive: &Drive) -> Result<u64, Self::Error>;

    /// Periodic upkeep at `now_ns` (the OpenCR heartbeat, the XL430 bus-watchdog check, at
    /// once when the last cycle failed).
    ///
    /// # Errors
    /// The failed transaction.
    fn service(&mut self, now_ns: u64, after_failure: bool) -> Result<(), Self::Error>;

    /// Present speed and position of both wheels.
    ///
    /// # Errors
    /// The failed transaction.
    fn read_state(&mut self) -> Result<Readback, Self::Error>;

    /// The battery, where the device has a register for it (the OpenCR); `None` for one
    /// without (the XL430 pair, powered from the OpenCR or a supply the bridge cannot see).
    ///
    /// # Errors
    /// The failed transaction.
    fn read_battery(&mut self) -> Option<Result<BatteryReading, Self::Error>> {
        None
    }

    /// Zero, then torque off; every step is attempted.
    ///
    /// # Errors
    /// The first failed step.
    fn stop(&mut self) -> Result<(), Self::Error>;
}
