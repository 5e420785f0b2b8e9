//! Planar types of a differential-drive robot: geometry, limits, body twist, wheel speeds,
//! pose. The mapping that needs trigonometry (the offset point) lives in `lightseek-core`.

use serde::{Deserialize, Serialize};

use crate::constants::{
    MAX_ANGULAR_RADPS, MAX_LINEAR_MPS, MAX_WHEEL_RADPS, SENSOR_OFFSET_M, WHEEL_RADIUS_M, WHEEL_SEPARATION_M,
};

/// Robot geometry as the kinematics see it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffDriveGeometry {
    /// Wheel radius.
    pub wheel_radius_m: f64,
    /// Distance between the wheels' contact points.
    pub wheel_separation_m: f64,
    /// Distance of the light sensor ahead of the axle midpoint; must be > 0, or the point
    /// cannot move sideways.
    pub sensor_offset_m: f64,
}

impl DiffDriveGeometry {
    /// TurtleBot3 Burger with the sensor [`SENSOR_OFFSET_M`] ahead of the axle.
    pub const TB3_BURGER: DiffDriveGeometry = DiffDriveGeometry {
        wheel_radius_m: WHEEL_RADIUS_M,
        wheel_separation_m: WHEEL_SEPARATION_M,
        sensor_offset_m: SENSOR_OFFSET_M,
    };
}

impl Default for DiffDriveGeometry {
    fn default() -> Self {
        Self::TB3_BURGER
    }
}

/// Motion limits. Commands are scaled down together so none of them is exceeded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveLimits {
    /// Largest forward or backward speed.
    pub max_linear_mps: f64,
    /// Largest turn rate.
    pub max_angular_radps: f64,
    /// Largest wheel speed.
    pub max_wheel_radps: f64,
}

impl DriveLimits {
    /// TB3 Burger: 0.22 m/s and 2.84 rad/s (teleop limits), wheels at the XL430's default
    /// velocity limit 265 x 0.229 rpm.
    pub const TB3_BURGER: DriveLimits = DriveLimits {
        max_linear_mps: MAX_LINEAR_MPS,
        max_angular_radps: MAX_ANGULAR_RADPS,
        max_wheel_radps: MAX_WHEEL_RADPS,
    };

    /// True when every limit is finite, > 0 and no wider than `robot`'s.
    pub fn within(&self, robot: &DriveLimits) -> bool {
        self.check_tightens(robot).is_ok()
    }

    /// The one rule for configured limits (the controller's `[controller.drive] limits`, the
    /// motor bridge's `[limits]`, the ROS 2 bridge's `[cmd_vel]`): each finite, > 0 and no
    /// wider than `robot`'s; a config may tighten them, never widen them. The first broken
    /// one, in field order.
    pub fn check_tightens(&self, robot: &DriveLimits) -> Result<(), LimitError> {
        for (field, value, max) in [
            ("max_linear_mps", self.max_linear_mps, robot.max_linear_mps),
            ("max_angular_radps", self.max_angular_radps, robot.max_angular_radps),
            ("max_wheel_radps", self.max_wheel_radps, robot.max_wheel_radps),
        ] {
            if !(value.is_finite() && value > 0.0 && value <= max) {
                return Err(LimitError { field, value, max });
            }
        }
        Ok(())
    }
}

/// A configured limit that breaks [`DriveLimits::check_tightens`]: not finite and > 0, or
/// wider than the robot's. Displays the rule; the caller names the key (`{section}.{field}`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitError {
    /// The field of [`DriveLimits`] (`max_linear_mps`, ...).
    pub field: &'static str,
    /// The value given.
    pub value: f64,
    /// The robot's limit.
    pub max: f64,
}

impl core::fmt::Display for LimitError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.value.is_finite() && self.value > 0.0 {
            write!(
                f,
                "must be <= {}, the TurtleBot3 Burger's limit (a config may tighten it, never widen it)",
                self.max
            )
        } else {
            f.write_str("must be finite and > 0")
        }
    }
}

impl Default for DriveLimits {
    fn default() -> Self {
        Self::TB3_BURGER
    }
}

/// Linear and angular velocity of the robot body.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Forward speed.
    pub linear_mps: f64,
    /// Turn rate, counter-clockwise positive.
    pub angular_radps: f64,
}

impl Twist {
    /// Standing still.
    pub const ZERO: Twist = Twist { linear_mps: 0.0, angular_radps: 0.0 };
}

/// Wheel angular velocities, each in its wheel's forward sense.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelSpeeds {
    /// Left wheel.
    pub left_radps: f64,
    /// Right wheel.
    pub right_radps: f64,
}

/// Planar pose of a robot reference point (the axle midpoint unless said otherwise).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    /// Position along the world x axis.
    pub x_m: f64,
    /// Position along the world y axis.
    pub y_m: f64,
    /// Heading from the world x axis, counter-clockwise.
    pub theta_rad: f64,
}

impl Pose {
    /// A pose from its three coordinates.
    pub const fn new(x_m: f64, y_m: f64, theta_rad: f64) -> Self {
        Pose { x_m, y_m, theta_rad }
    }

    /// True when every coordinate is finite.
    pub fn is_finite(&self) -> bool {
        self.x_m.is_finite() && self.y_m.is_finite() && self.theta_rad.is_finite()
    }
}

/// Wheel speeds `(v -+ Om L/2) / r`.
pub fn twist_to_wheels(t: Twist, g: &DiffDriveGeometry) -> WheelSpeeds {
    let half = 0.5 * t.angular_radps * g.wheel_separation_m;
    WheelSpeeds {
        left_radps: (t.linear_mps - half) / g.wheel_radius_m,
        right_radps: (t.linear_mps + half) / g.wheel_radius_m,
    }
}

/// Inverse of [`twist_to_wheels`].
pub fn wheels_to_twist(w: WheelSpeeds, g: &DiffDriveGeometry) -> Twist {
    Twist {
        linear_mps: 0.5 * g.wheel_radius_m * (w.left_radps + w.right_radps),
        angular_radps: g.wheel_radius_m * (w.right_radps - w.left_radps) / g.wheel_separation_m,
    }
}
