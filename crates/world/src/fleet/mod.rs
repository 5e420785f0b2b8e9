//! Several robots in one field: where each starts (as measured with a tape), what the
//! simulator gets wrong on purpose (wheel radius, start pose, sensor calibration), how a
//! robot's odometry maps into the fleet's shared frame, and how close the robots came to each
//! other.
//!
//! Nothing here couples two robots: each robot keeps its own world, stack and bus; the field
//! is the one thing they share (each sensor seeing it through its own calibration), and the
//! separation is judged from outside (docs/fleet.md).
//!
//! - [`calibration`]: each robot's sensor gain and offset error;
//! - [`config`]: the fleet file (`[[robots]]` with `id`, `x_m`, `y_m`, `heading_deg`;
//!   `[sim_error]`), validated with errors that name the key;
//! - [`error_model`]: each robot's true wheel radius and start pose, drawn from the seed;
//! - the shared frame and its drift bound are `lightseek-fleet`'s (the link computes them on
//!   the robot), re-exported here;
//! - [`separation`]: the Burger's body, minimum distances and contacts over a run.

pub mod calibration;
pub mod config;
pub mod error_model;
pub mod separation;

pub use calibration::SensorCalibration;
pub use config::{FleetConfig, RobotStart, SimError};
pub use error_model::OdometryError;
pub use lightseek_fleet::{DriftBound, SharedFrame};
pub use separation::{BODY_BEHIND_AXLE_M, BODY_RADIUS_M, Separation, SeparationPair, bodies_overlap, body_centre};
