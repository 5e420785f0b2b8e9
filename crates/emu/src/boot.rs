//! The device a motor kind names, powered up: what tb3-sim plays on its motor port.

use lightseek_tb3::MotorKind;

use crate::device::MotorDevice;
use crate::error::EmuError;
use crate::opencr::FakeOpencr;
use crate::xl430::FakeXl430Pair;

/// A freshly booted emulator of `kind` at `now_ns` (allocated once, at startup).
///
/// # Errors
/// [`EmuError::Table`] if its control table cannot hold its boot values.
pub fn boot(kind: MotorKind, now_ns: u64) -> Result<Box<dyn MotorDevice + Send>, EmuError> {
    Ok(match kind {
        MotorKind::Opencr => Box::new(FakeOpencr::new(now_ns)?),
        MotorKind::Xl430 => Box::new(FakeXl430Pair::new(now_ns)?),
    })
}
