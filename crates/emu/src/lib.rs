//! Sans-IO emulators of lightseek's devices, shared by `tb3-sim` and every test, and the
//! motor path's arithmetic for the offline simulator.
//!
//! - [`firmware`]: the OpenCR firmware's command clamp and inverse kinematics;
//! - [`xl430`]: the XL430-W250-T servo;
//! - [`motor_path`]: host encoding + device decoding, command to wheel speeds.
//!
//! No I/O, no clock (time is a parameter), no allocation per packet.

pub mod firmware;
pub mod motor_path;
pub mod xl430;
