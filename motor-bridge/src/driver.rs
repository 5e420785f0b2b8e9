//! The driver a motor kind names: the one place that chooses between the two paths.

use lightseek_tb3::{DriveLimits, MotorKind};

use crate::device::MotorDevice;
use crate::link::Link;
use crate::opencr::OpenCr;
use crate::transport::Transport;
use crate::xl430::Xl430;

/// The driver for `kind` on `link`, never commanding beyond `limits`.
pub fn driver<T: Transport + 'static>(kind: MotorKind, link: Link<T>, limits: DriveLimits) -> Box<dyn MotorDevice<T>> {
    match kind {
        MotorKind::Opencr => Box::new(OpenCr::new(link, limits)),
        MotorKind::Xl430 => Box::new(Xl430::new(link, limits)),
    }
}
