//! The driver a motor kind names: the one place that chooses between the two paths. It is
//! a [`WheelDrive`] (the wheels, for the loop) with the Dynamixel link underneath (its
//! counters and its transport, which the loop closes and reopens).

use lightseek_device::{BatteryReading, ConnectError, Drive, Readback, WheelDrive};
use lightseek_tb3::{DriveLimits, MotorKind};

use crate::link::{Link, LinkError};
use crate::opencr::OpenCr;
use crate::transport::Transport;
use crate::xl430::Xl430;

/// The OpenCR board or the XL430 pair, on a link over transport `T`.
pub enum Driver<T> {
    /// The OpenCR board.
    Opencr(OpenCr<T>),
    /// The XL430 pair.
    Xl430(Xl430<T>),
}

/// The driver for `kind` on `link`, never commanding beyond `limits`.
pub fn driver<T: Transport>(kind: MotorKind, link: Link<T>, limits: DriveLimits) -> Driver<T> {
    match kind {
        MotorKind::Opencr => Driver::Opencr(OpenCr::new(link, limits)),
        MotorKind::Xl430 => Driver::Xl430(Xl430::new(link, limits)),
    }
}

impl<T: Transport> Driver<T> {
    /// The link: its counters and write times.
    pub fn link(&self) -> &Link<T> {
        match self {
            Self::Opencr(d) => &d.link,
            Self::Xl430(d) => &d.link,
        }
    }

    /// The link, to close or replace its transport.
    pub fn link_mut(&mut self) -> &mut Link<T> {
        match self {
            Self::Opencr(d) => &mut d.link,
            Self::Xl430(d) => &mut d.link,
        }
    }

    /// The path in use, as a wheel drive.
    fn wheels(&mut self) -> &mut dyn WheelDrive<Error = LinkError> {
        match self {
            Self::Opencr(d) => d,
            Self::Xl430(d) => d,
        }
    }
}

impl<T: Transport> WheelDrive for Driver<T> {
    type Error = LinkError;

    fn connect(&mut self, reconnect: bool) -> Result<(), ConnectError<LinkError>> {
        self.wheels().connect(reconnect)
    }

    fn write_command(&mut self, drive: &Drive) -> Result<u64, LinkError> {
        self.wheels().write_command(drive)
    }

    fn service(&mut self, now_ns: u64, after_failure: bool) -> Result<(), LinkError> {
        self.wheels().service(now_ns, after_failure)
    }

    fn read_state(&mut self) -> Result<Readback, LinkError> {
        self.wheels().read_state()
    }

    fn read_battery(&mut self) -> Option<Result<BatteryReading, LinkError>> {
        self.wheels().read_battery()
    }

    fn stop(&mut self) -> Result<(), LinkError> {
        self.wheels().stop()
    }
}
