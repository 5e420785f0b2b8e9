//! The lightseek control law: a planar single-integrator extremum seeking controller whose
//! dither amplitudes are adapted by a gradient estimate from a Geometric-based Extended Kalman
//! Filter (Bajpai, Elgohary, Eisa), plus the TurtleBot3 kinematics that turn its output into
//! wheel commands.
//!
//! Pure: no I/O, no clocks, no allocation per step, static-size matrices. The binaries wire
//! time and devices to it.

pub mod esc;
pub mod filters;
pub mod gekf;
pub mod homing;
pub mod kinematics;
pub mod odometry;
pub mod params;
pub mod stall;

pub use esc::{Assist, Esc, EscCounters, EscFault, EscOutput, MeasureOutcome, Measurement, TickFlags};
pub use gekf::{DitherGains, FULL_NOISE_BOUND_RATIO, Gekf, Observation, UpdateOutcome, interval_gain};
pub use kinematics::{DiffDriveGeometry, DriveCommand, DriveLimits, Twist, WheelSpeeds, drive_command};
pub use odometry::{Odometry, Pose, wrap_angle};
pub use params::{
    ControllerParams, Design, EscParams, GekfParams, HomingParams, HpfInit, HpfParams, MeasurementModel, Objective,
    StateNoise, TABLE,
};
