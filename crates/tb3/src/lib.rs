//! The TurtleBot3 Burger as lightseek drives it: one home for its constants (geometry,
//! limits, the units of its XL430 wheels and OpenCR board) and for the planar types that the
//! controller, the simulated world, the device emulators and the motor bridge share.
//!
//! `no_std`, no allocation, no floating-point functions beyond arithmetic, so the protocol
//! codecs can use it too.
#![no_std]

pub mod constants;
pub mod geometry;
pub mod motor;

pub use constants::*;
pub use geometry::{
    DiffDriveGeometry, DriveLimits, LimitError, Pose, Twist, WheelSpeeds, twist_to_wheels, wheels_to_twist,
};
pub use motor::{MotorKind, UnknownMotorKind};
