//! Numbers of the TurtleBot3 Burger and its motors (ROBOTIS e-manual, OpenCR firmware,
//! XL430-W250-T control table); `docs/hardware.md` in the repository cites each source.

use core::f64::consts::TAU;

/// Wheel radius.
pub const WHEEL_RADIUS_M: f64 = 0.033;
/// Distance between the wheels' contact points.
pub const WHEEL_SEPARATION_M: f64 = 0.160;
/// Radius of the robot's footprint.
pub const ROBOT_RADIUS_M: f64 = 0.105;
/// Where lightseek mounts the light sensor: this far ahead of the axle midpoint.
pub const SENSOR_OFFSET_M: f64 = 0.10;

/// Encoder ticks per wheel revolution (XL430 present position).
pub const TICKS_PER_REV: u32 = 4096;
/// One raw XL430 velocity unit (goal and present velocity, and the OpenCR's present velocity).
pub const RPM_PER_VELOCITY_UNIT: f64 = 0.229;
/// [`RPM_PER_VELOCITY_UNIT`] in rad/s.
pub const RADPS_PER_VELOCITY_UNIT: f64 = RPM_PER_VELOCITY_UNIT * TAU / 60.0;
/// The XL430-W250-T's default velocity limit register (address 44), in raw units.
pub const XL430_VELOCITY_LIMIT_RAW: i32 = 265;
/// The wheel speed that limit allows: 265 x 0.229 rpm.
pub const MAX_WHEEL_RADPS: f64 = XL430_VELOCITY_LIMIT_RAW as f64 * RADPS_PER_VELOCITY_UNIT;

/// Forward speed limit of the Burger (ROBOTIS teleop).
pub const MAX_LINEAR_MPS: f64 = 0.22;
/// Turn rate limit of the Burger (ROBOTIS teleop).
pub const MAX_ANGULAR_RADPS: f64 = 2.84;

/// The OpenCR's command items are m/s x 100 and rad/s x 100: a resolution of 0.01.
pub const OPENCR_CMD_SCALE: f64 = 100.0;
/// The gear-motor speed (rpm) the OpenCR firmware derives its own Burger clamp from.
pub const OPENCR_MOTOR_RPM: f64 = 61.0;
/// The OpenCR firmware's forward clamp: rim speed at [`OPENCR_MOTOR_RPM`] (about 0.2108 m/s).
pub const OPENCR_MAX_LINEAR_MPS: f64 = WHEEL_RADIUS_M * TAU * OPENCR_MOTOR_RPM / 60.0;
/// The OpenCR firmware's turn clamp: its forward clamp over half the track (about 2.635 rad/s).
pub const OPENCR_MAX_ANGULAR_RADPS: f64 = OPENCR_MAX_LINEAR_MPS / (WHEEL_SEPARATION_M / 2.0);
