//! Sans-IO emulators of lightseek's devices, shared by `tb3-sim` and every test, and the
//! motor path's arithmetic for the offline simulator.
//!
//! - [`device`]: the [`MotorDevice`] interface both motor emulators implement;
//! - [`firmware`]: the OpenCR firmware's command clamp and inverse kinematics;
//! - [`opencr`], [`xl430`]: the fake OpenCR and the fake XL430 pair;
//! - [`faults`]: the one motor fault model (how replies are spoiled);
//! - [`port`]: parser, device and faults: bytes in, replies out;
//! - [`boot`]: the device a [`MotorKind`](lightseek_tb3::MotorKind) names;
//! - [`motor_path`]: host encoding + device decoding, command to wheel speeds;
//! - [`sensor`]: the fake `$LUX` light-sensor board and its faults;
//! - [`error`]: what can go wrong inside an emulator.
//!
//! Modules depend downward only: `device` <- `opencr`, `xl430` <- `boot`; `port` and
//! `faults` sit on the trait. No I/O, no clock (time is a parameter), no allocation per
//! packet or reading. The emulators play a Burger: geometry, units and limits come from
//! `lightseek-tb3`, and the plant's state comes in as plain values ([`PresentWheels`]).

pub mod boot;
pub mod device;
pub mod error;
pub mod faults;
pub mod firmware;
pub mod motor_path;
pub mod opencr;
pub mod port;
pub mod sensor;
pub mod xl430;

pub use boot::boot;
pub use device::{MotorDevice, MotorTruth, PresentWheels};
pub use error::EmuError;
pub use faults::MotorFaults;
pub use opencr::FakeOpencr;
pub use port::{Exchange, MotorBus};
pub use sensor::{FakeSensor, LightFaults};
pub use xl430::{FakeXl430, FakeXl430Pair, Side};
