//! The host side of the two wheel-command encodings: what the bridge puts on the wire for a
//! (safe) command, so the bridge, the emulators' tests and the offline simulator's model of
//! the motor path all use the same rounding and clamping.
//!
//! Both encoders round to the device's unit, never exceed the given limits (a bound is
//! floored, so rounding cannot step over it) and turn a non-finite value into 0.

use lightseek_tb3::{DriveLimits, OPENCR_CMD_SCALE, RADPS_PER_VELOCITY_UNIT, Twist, WheelSpeeds};

use crate::units;

/// The raw `(cmd_velocity_linear_x, cmd_velocity_angular_z)` the OpenCR gets for `twist`,
/// in m/s x 100 and rad/s x 100, within `limits`' linear and angular limits.
#[must_use]
pub fn opencr_twist_raw(twist: Twist, limits: &DriveLimits) -> (i32, i32) {
    let max_linear = bound(limits.max_linear_mps * OPENCR_CMD_SCALE);
    let max_angular = bound(limits.max_angular_radps * OPENCR_CMD_SCALE);
    let linear = units::linear_mps_to_cmd(twist.linear_mps).unwrap_or(0).clamp(-max_linear, max_linear);
    let angular = units::angular_radps_to_cmd(twist.angular_radps).unwrap_or(0).clamp(-max_angular, max_angular);
    (linear, angular)
}

/// The raw `(left, right)` goal velocities (0.229 rpm units, forward positive) the XL430
/// pair gets for `wheels`, within `limits`' wheel limit.
#[must_use]
pub fn xl430_goal_raw(wheels: WheelSpeeds, limits: &DriveLimits) -> (i32, i32) {
    let max = bound(limits.max_wheel_radps / RADPS_PER_VELOCITY_UNIT);
    let raw = |w: f64| units::radps_to_velocity_raw(w).unwrap_or(0).clamp(-max, max);
    (raw(wheels.left_radps), raw(wheels.right_radps))
}

/// Largest raw magnitude not above `limit_raw`; a tiny tolerance absorbs representation
/// error such as 0.22 x 100 = 22.000000000000004 or 6.35492 rad/s = 264.99999999999994 units.
/// A negative or non-finite limit allows nothing.
fn bound(limit_raw: f64) -> i32 {
    let limit = limit_raw + 1e-9;
    if !(limit.is_finite() && limit >= 0.0) {
        return 0;
    }
    if limit >= f64::from(i32::MAX) {
        return i32::MAX;
    }
    // Non-negative and in range: truncation is the floor (no `f64::floor` in `core`).
    limit as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: DriveLimits = DriveLimits::TB3_BURGER;

    fn twist(linear_mps: f64, angular_radps: f64) -> Twist {
        Twist { linear_mps, angular_radps }
    }

    fn wheels(left_radps: f64, right_radps: f64) -> WheelSpeeds {
        WheelSpeeds { left_radps, right_radps }
    }

    #[test]
    fn opencr_twist_raw_scales_rounds_and_never_exceeds_the_limits() {
        assert_eq!(opencr_twist_raw(twist(0.1, -1.5), &L), (10, -150));
        assert_eq!(opencr_twist_raw(twist(0.126, 0.004), &L), (13, 0));
        assert_eq!(opencr_twist_raw(twist(0.22, 2.84), &L), (22, 284));
        assert_eq!(opencr_twist_raw(twist(0.2249, -2.8449), &L), (22, -284));
        assert_eq!(opencr_twist_raw(twist(f64::NAN, f64::INFINITY), &L), (0, 0));
    }

    #[test]
    fn xl430_goal_raw_rounds_to_0_229_rpm_units_within_the_limit() {
        // 1 rad/s = 9.5493 rpm = 41.7 units.
        assert_eq!(xl430_goal_raw(wheels(1.0, -1.0), &L), (42, -42));
        assert_eq!(xl430_goal_raw(wheels(6.355, -6.355), &L), (265, -265));
        assert_eq!(xl430_goal_raw(wheels(6.4, f64::NAN), &L), (265, 0));
        // The exact limit (265 units) is reached despite its representation error.
        assert_eq!(xl430_goal_raw(wheels(L.max_wheel_radps, -L.max_wheel_radps), &L), (265, -265));
    }

    #[test]
    fn bounds_are_floored_and_bad_limits_allow_nothing() {
        assert_eq!(bound(22.000000000000004), 22);
        assert_eq!(bound(21.7), 21);
        assert_eq!(bound(-1.0), 0);
        assert_eq!(bound(f64::NAN), 0);
        assert_eq!(bound(f64::INFINITY), 0);
        assert_eq!(bound(1e300), i32::MAX);
        let tight = DriveLimits { max_linear_mps: 0.05, max_angular_radps: 0.5, max_wheel_radps: 1.0 };
        assert_eq!(opencr_twist_raw(twist(0.2, -2.0), &tight), (5, -50));
        assert_eq!(xl430_goal_raw(wheels(3.0, -3.0), &tight), (41, -41));
    }
}
