//! What the OpenCR's TurtleBot3 firmware does with a velocity command: scale the raw items
//! back to m/s and rad/s, clamp them to its own Burger limits, and turn the twist into XL430
//! goal velocities by inverse kinematics, truncated toward zero and held within the servos'
//! velocity limit. Pure: the fake OpenCR and [`crate::motor_path`] both call it.

use lightseek_dxl::units;
use lightseek_tb3::{
    OPENCR_MAX_ANGULAR_RADPS, OPENCR_MAX_LINEAR_MPS, RADPS_PER_VELOCITY_UNIT, Twist, WHEEL_RADIUS_M,
    WHEEL_SEPARATION_M, WheelSpeeds, XL430_VELOCITY_LIMIT_RAW,
};

/// The twist the firmware keeps for the raw `cmd_velocity_linear_x` and
/// `cmd_velocity_angular_z` (x 100), after its clamp of about 0.2108 m/s and 2.635 rad/s.
#[must_use]
pub fn commanded_twist(linear_raw: i32, angular_raw: i32) -> Twist {
    Twist {
        linear_mps: units::cmd_to_linear_mps(linear_raw).clamp(-OPENCR_MAX_LINEAR_MPS, OPENCR_MAX_LINEAR_MPS),
        angular_radps: units::cmd_to_angular_radps(angular_raw)
            .clamp(-OPENCR_MAX_ANGULAR_RADPS, OPENCR_MAX_ANGULAR_RADPS),
    }
}

/// The firmware's inverse kinematics: `(left, right)` goal velocities in 0.229 rpm units,
/// forward positive, truncated toward zero and clamped to the XL430 velocity limit.
#[must_use]
pub fn wheel_goal_raw(twist: Twist) -> (i32, i32) {
    let half_mps = twist.angular_radps * WHEEL_SEPARATION_M / 2.0;
    let limit = f64::from(XL430_VELOCITY_LIMIT_RAW);
    // `as` truncates toward zero (and maps NaN to 0), like the firmware's float-to-int cast.
    let raw = |rim_mps: f64| (rim_mps / WHEEL_RADIUS_M / RADPS_PER_VELOCITY_UNIT).clamp(-limit, limit) as i32;
    (raw(twist.linear_mps - half_mps), raw(twist.linear_mps + half_mps))
}

/// Raw goal velocities as wheel speeds.
#[must_use]
pub fn raw_to_wheels(left_raw: i32, right_raw: i32) -> WheelSpeeds {
    WheelSpeeds {
        left_radps: units::velocity_raw_to_radps(left_raw),
        right_radps: units::velocity_raw_to_radps(right_raw),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_firmware_clamps_to_its_burger_limits() {
        assert!((OPENCR_MAX_LINEAR_MPS - 0.2108).abs() < 1e-4);
        assert!((OPENCR_MAX_ANGULAR_RADPS - 2.635).abs() < 1e-3);
        let t = commanded_twist(-50, 900);
        assert_eq!(t, Twist { linear_mps: -OPENCR_MAX_LINEAR_MPS, angular_radps: OPENCR_MAX_ANGULAR_RADPS });
        assert_eq!(commanded_twist(10, -150), Twist { linear_mps: 0.1, angular_radps: -1.5 });
    }

    #[test]
    fn inverse_kinematics_truncate_and_respect_the_velocity_limit() {
        // 0.1 m/s -> 126.37 units, truncated to 126.
        assert_eq!(wheel_goal_raw(Twist { linear_mps: 0.1, angular_radps: 0.0 }), (126, 126));
        assert_eq!(wheel_goal_raw(Twist { linear_mps: 0.0, angular_radps: 1.0 }), (-101, 101));
        assert_eq!(wheel_goal_raw(Twist { linear_mps: -0.5, angular_radps: 0.0 }), (-265, -265));
        assert_eq!(wheel_goal_raw(Twist { linear_mps: f64::NAN, angular_radps: 0.0 }), (0, 0));
    }
}
