//! The interface of an emulated motor device (the fake OpenCR or the fake XL430 pair), so
//! the port layer, tb3-sim's world loop and the tests drive either without knowing which.

use lightseek_dxl::device::WrittenRange;
use lightseek_dxl::{Handled, InstructionPacket};
use lightseek_tb3::{MotorKind, Twist, WheelSpeeds};

use crate::error::EmuError;

/// What the device is doing with the wheels, for the ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorTruth {
    /// The command in force after the device's clamping and watchdogs.
    pub command: Twist,
    /// A watchdog or torque-off holds the wheels at zero.
    pub zeroed: bool,
}

/// The plant's wheels as the encoders see them (forward positive), in device units: the
/// emulators take the plant's state as plain values, not the simulated world itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PresentWheels {
    /// Left encoder, 4096 ticks per revolution.
    pub left_ticks: i32,
    /// Right encoder, 4096 ticks per revolution.
    pub right_ticks: i32,
    /// Left wheel speed in 0.229 rpm units.
    pub left_velocity_raw: i32,
    /// Right wheel speed in 0.229 rpm units.
    pub right_velocity_raw: i32,
}

/// One emulated motor device on its Dynamixel bus. Time is a parameter (`now_ns`, any
/// monotonic clock), nothing does I/O.
pub trait MotorDevice {
    /// Which motor path it plays.
    fn kind(&self) -> MotorKind;

    /// Answers one instruction packet received at `now_ns`, writing the status packets into
    /// `out` (any instruction also feeds the device's watchdogs).
    ///
    /// # Errors
    /// [`EmuError::Reply`] if the replies do not fit `out`; [`EmuError::Table`] if the
    /// device cannot update its own table.
    fn handle(&mut self, packet: &InstructionPacket<'_>, now_ns: u64, out: &mut [u8]) -> Result<Handled, EmuError>;

    /// Advances the device's clock: its watchdogs and clock items.
    ///
    /// # Errors
    /// [`EmuError`] if the device cannot update its own table.
    fn tick(&mut self, now_ns: u64) -> Result<(), EmuError>;

    /// The wheel speeds the device commands now, forward positive (zero when held).
    fn wheel_command(&self) -> WheelSpeeds;

    /// The command in force and whether the wheels are held at zero.
    fn truth(&self) -> MotorTruth;

    /// Copies the plant's encoders and speeds into the present items.
    ///
    /// # Errors
    /// [`EmuError`] if the device cannot update its own table.
    fn update_present(&mut self, present: PresentWheels) -> Result<(), EmuError>;

    /// True if a host write of `range` sets the wheel command (OpenCR `cmd_velocity`, XL430
    /// goal velocity).
    fn is_command(&self, range: WrittenRange) -> bool;

    /// Watchdog zeroings so far (OpenCR heartbeat or XL430 bus watchdog trips).
    fn watchdog_events(&self) -> u64;
}

impl<D: MotorDevice + ?Sized> MotorDevice for Box<D> {
    fn kind(&self) -> MotorKind {
        (**self).kind()
    }
    fn handle(&mut self, packet: &InstructionPacket<'_>, now_ns: u64, out: &mut [u8]) -> Result<Handled, EmuError> {
        (**self).handle(packet, now_ns, out)
    }
    fn tick(&mut self, now_ns: u64) -> Result<(), EmuError> {
        (**self).tick(now_ns)
    }
    fn wheel_command(&self) -> WheelSpeeds {
        (**self).wheel_command()
    }
    fn truth(&self) -> MotorTruth {
        (**self).truth()
    }
    fn update_present(&mut self, present: PresentWheels) -> Result<(), EmuError> {
        (**self).update_present(present)
    }
    fn is_command(&self, range: WrittenRange) -> bool {
        (**self).is_command(range)
    }
    fn watchdog_events(&self) -> u64 {
        (**self).watchdog_events()
    }
}
