//! The whole motor path as pure arithmetic: what the wheels are told to do for a command the
//! bridge sends, through the host's encoding ([`lightseek_dxl::command`]) and the device's
//! own decoding (the OpenCR firmware's clamp and inverse kinematics, or the XL430's goal
//! velocity limit): the same functions the bridge and the fake devices run. The offline
//! simulator applies it so it sees the command resolution the robot sees.

use lightseek_dxl::command::{opencr_twist_raw, xl430_goal_raw};
use lightseek_tb3::{DriveLimits, MotorKind, Twist, WheelSpeeds, XL430_VELOCITY_LIMIT_RAW};

use crate::firmware;
use crate::xl430::limit_goal;

/// The wheel speeds the devices command for a (safe) command: `twist` on the OpenCR path,
/// `wheels` on the XL430 path, each encoded within `limits` as the bridge does.
#[must_use]
pub fn applied_wheels(kind: MotorKind, twist: Twist, wheels: WheelSpeeds, limits: &DriveLimits) -> WheelSpeeds {
    match kind {
        MotorKind::Opencr => {
            let (linear_raw, angular_raw) = opencr_twist_raw(twist, limits);
            let (left, right) = firmware::wheel_goal_raw(firmware::commanded_twist(linear_raw, angular_raw));
            firmware::raw_to_wheels(left, right)
        }
        MotorKind::Xl430 => {
            let (left, right) = xl430_goal_raw(wheels, limits);
            let limit = |goal| limit_goal(goal, XL430_VELOCITY_LIMIT_RAW);
            firmware::raw_to_wheels(limit(left), limit(right))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_tb3::{DiffDriveGeometry, RADPS_PER_VELOCITY_UNIT, twist_to_wheels};

    const L: DriveLimits = DriveLimits::TB3_BURGER;
    const U: f64 = RADPS_PER_VELOCITY_UNIT;

    fn both(linear_mps: f64, angular_radps: f64) -> (Twist, WheelSpeeds) {
        let t = Twist { linear_mps, angular_radps };
        (t, twist_to_wheels(t, &DiffDriveGeometry::TB3_BURGER))
    }

    fn applied(kind: MotorKind, linear_mps: f64, angular_radps: f64) -> (f64, f64) {
        let (t, w) = both(linear_mps, angular_radps);
        let a = applied_wheels(kind, t, w, &L);
        (a.left_radps, a.right_radps)
    }

    #[test]
    fn the_opencr_path_rounds_to_0_01_then_truncates_to_whole_units() {
        // 0.104 m/s -> 10 (0.10 m/s) -> 126.37 units -> 126.
        assert_eq!(applied(MotorKind::Opencr, 0.104, 0.0), (126.0 * U, 126.0 * U));
        // Turning in place at 1.004 rad/s -> 100 (1.00 rad/s) -> -101 / 101.
        assert_eq!(applied(MotorKind::Opencr, 0.0, 1.004), (-101.0 * U, 101.0 * U));
        // 0.22 m/s passes the host's limit but not the firmware's 0.2108 m/s: 265 units.
        assert_eq!(applied(MotorKind::Opencr, 0.22, 0.0), (265.0 * U, 265.0 * U));
        assert_eq!(applied(MotorKind::Opencr, 0.004, 0.004), (0.0, 0.0), "below the resolution");
    }

    #[test]
    fn the_xl430_path_rounds_to_0_229_rpm_units() {
        let w = |l: f64, r: f64| WheelSpeeds { left_radps: l, right_radps: r };
        let a = applied_wheels(MotorKind::Xl430, Twist::ZERO, w(2.0, -3.0), &L);
        assert_eq!(a, w(83.0 * U, -125.0 * U));
        let a = applied_wheels(MotorKind::Xl430, Twist::ZERO, w(100.0, f64::NAN), &L);
        assert_eq!(a, w(265.0 * U, 0.0));
        // The XL430 path ignores the twist, the OpenCR path the wheel speeds.
        let a = applied_wheels(MotorKind::Opencr, Twist::ZERO, w(2.0, 2.0), &L);
        assert_eq!(a, w(0.0, 0.0));
    }

    #[test]
    fn both_paths_stay_within_the_limits_and_near_the_demand() {
        for (v, om) in [(0.1, 0.5), (-0.05, -1.2), (0.2, 0.0), (0.0, -2.0), (0.013, 0.37)] {
            let (_, demand) = both(v, om);
            for kind in MotorKind::ALL {
                let (l, r) = applied(kind, v, om);
                assert!(l.abs() <= 265.0 * U + 1e-12 && r.abs() <= 265.0 * U + 1e-12, "{kind} ({v}, {om})");
                // Within one unit (XL430) or the 0.01 command resolution plus a unit (OpenCR).
                let tol = match kind {
                    MotorKind::Xl430 => U,
                    MotorKind::Opencr => U + (0.005 + 0.005 * 0.08) / 0.033,
                };
                assert!((l - demand.left_radps).abs() <= tol, "{kind} ({v}, {om}): {l} vs {}", demand.left_radps);
                assert!((r - demand.right_radps).abs() <= tol, "{kind} ({v}, {om}): {r} vs {}", demand.right_radps);
            }
        }
    }
}
