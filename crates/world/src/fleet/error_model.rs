//! What the simulator gets wrong on purpose about each robot, as a real fleet would: the
//! true wheel radius differs from the nominal one the odometry assumes (both wheels by the
//! same factor), and the robot does not stand exactly where the tape said.

use std::f64::consts::TAU;

use lightseek_tb3::Pose;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::plant::Tb3PlantParams;

/// Mixed with the fleet's seed and a robot's id, so each robot draws its own errors and
/// adding a robot does not change the others'.
const STREAM_SALT: u64 = 0x6F1E_E7D2_4C3A_9B85;

/// One robot's errors: its true wheel radius over the nominal, and its true start pose minus
/// the measured one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryError {
    /// True wheel radius / nominal (1.02: the wheels are 2 % larger than the odometry thinks).
    pub wheel_radius_scale: f64,
    /// True start x minus measured (shared frame).
    pub start_dx_m: f64,
    /// True start y minus measured.
    pub start_dy_m: f64,
    /// True start heading minus measured.
    pub start_dheading_rad: f64,
}

impl Default for OdometryError {
    fn default() -> Self {
        Self::NONE
    }
}

impl OdometryError {
    /// A perfect robot: nominal wheels, the start exactly as measured.
    pub const NONE: OdometryError =
        OdometryError { wheel_radius_scale: 1.0, start_dx_m: 0.0, start_dy_m: 0.0, start_dheading_rad: 0.0 };

    /// Robot `robot_id`'s errors drawn from `seed`: the wheel-radius and heading errors have
    /// exactly the given magnitudes (fractions and radians) with a random sign, the position
    /// error exactly `position_m` in a random direction. Magnitudes, not spreads, so a
    /// matrix's "2 %" is 2 % for every robot.
    pub fn draw(wheel_radius: f64, heading_rad: f64, position_m: f64, seed: u64, robot_id: u16) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ STREAM_SALT ^ u64::from(robot_id).wrapping_mul(0x9E37_79B9));
        let mut sign = || if rng.random::<bool>() { 1.0 } else { -1.0 };
        let wheel_radius_scale = 1.0 + sign() * wheel_radius;
        let start_dheading_rad = sign() * heading_rad;
        let direction_rad = rng.random::<f64>() * TAU;
        OdometryError {
            wheel_radius_scale,
            start_dx_m: position_m * direction_rad.cos(),
            start_dy_m: position_m * direction_rad.sin(),
            start_dheading_rad,
        }
    }

    /// Where the robot really starts when the tape said `measured` (axle midpoint).
    pub fn true_start(&self, measured: &Pose) -> Pose {
        Pose::new(
            measured.x_m + self.start_dx_m,
            measured.y_m + self.start_dy_m,
            measured.theta_rad + self.start_dheading_rad,
        )
    }

    /// The plant's true parameters: the nominal ones with the wheel radius scaled.
    pub fn true_params(&self, nominal: &Tb3PlantParams) -> Tb3PlantParams {
        Tb3PlantParams { wheel_radius_m: nominal.wheel_radius_m * self.wheel_radius_scale, ..*nominal }
    }

    /// How far the true start is from the measured one.
    pub fn start_position_error_m(&self) -> f64 {
        self.start_dx_m.hypot(self.start_dy_m)
    }
}
