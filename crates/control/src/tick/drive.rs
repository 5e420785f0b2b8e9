//! Stage 5 of the tick: the ESC's planar demand (the sensor point's velocity) in the drive's
//! terms. The point robot follows it as it is; the diff drive maps it through the offset-point
//! kinematics at the odometry heading and saturates it, keeping its direction.

use lightseek_core::{DriveCommand, drive_command};

use crate::config::DriveConfig;

/// What the drive makes of a usable demand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Drive {
    /// The point robot: the demand is the command.
    Point,
    /// The wheels: speeds and twist after saturation.
    Wheels(DriveCommand),
}

/// `(ux_mps, uy_mps)` at heading `theta_rad` for `drive`; `None` when it cannot be driven
/// (non-finite, or refused by the mapping), which stops the robot.
pub(crate) fn map(drive: &DriveConfig, ux_mps: f64, uy_mps: f64, theta_rad: f64) -> Option<Drive> {
    match drive {
        DriveConfig::Holonomic {} => (ux_mps.is_finite() && uy_mps.is_finite()).then_some(Drive::Point),
        DriveConfig::DiffDrive { geometry, limits, .. } => {
            let command = drive_command(ux_mps, uy_mps, theta_rad, geometry, limits);
            (!command.refused).then_some(Drive::Wheels(command))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheels(ux_mps: f64, uy_mps: f64, theta_rad: f64) -> DriveCommand {
        match map(&DriveConfig::TB3_BURGER, ux_mps, uy_mps, theta_rad) {
            Some(Drive::Wheels(c)) => c,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_point_robot_takes_any_finite_demand() {
        let holonomic = DriveConfig::Holonomic {};
        assert_eq!(map(&holonomic, 5.0, -3.0, 1.0), Some(Drive::Point));
        assert_eq!(map(&holonomic, f64::NAN, 0.0, 0.0), None);
        assert_eq!(map(&holonomic, 0.0, f64::INFINITY, 0.0), None);
    }

    #[test]
    fn the_diff_drive_maps_the_offset_point_and_saturates() {
        // Straight ahead at heading 0, 0.1 m/s: within every limit, all linear.
        let c = wheels(0.1, 0.0, 0.0);
        assert_eq!((c.twist.linear_mps, c.twist.angular_radps, c.scale), (0.1, 0.0, 1.0));
        assert!((c.wheels.left_radps - 0.1 / 0.033).abs() < 1e-12, "{:?}", c.wheels);
        assert_eq!(c.wheels.left_radps, c.wheels.right_radps);
        // Heading pi/2: the same world-x demand is all turning.
        let c = wheels(0.01, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(c.twist.linear_mps.abs() < 1e-15);
        let d = lightseek_tb3::DiffDriveGeometry::TB3_BURGER.sensor_offset_m;
        assert!((c.twist.angular_radps - (-0.01 / d)).abs() < 1e-12, "{:?}", c.twist);
        // 1 m/s ahead: the wheels' limit binds first (6.36 rad/s, 0.210 m/s at the rim, below
        // the Burger's 0.22 m/s), so the demand is scaled to it.
        let c = wheels(1.0, 0.0, 0.0);
        let max_wheel_radps = lightseek_tb3::MAX_WHEEL_RADPS;
        assert!((max_wheel_radps - 6.354_918).abs() < 1e-6, "{max_wheel_radps}");
        assert!((c.demand_ratio - 1.0 / 0.033 / max_wheel_radps).abs() < 1e-12, "{}", c.demand_ratio);
        assert!((c.scale - 1.0 / c.demand_ratio).abs() < 1e-15);
        assert!((c.twist.linear_mps - 0.033 * max_wheel_radps).abs() < 1e-12, "{:?}", c.twist);
        assert!((c.wheels.left_radps - max_wheel_radps).abs() < 1e-12, "{:?}", c.wheels);
    }

    #[test]
    fn a_non_finite_demand_is_refused() {
        assert_eq!(map(&DriveConfig::TB3_BURGER, f64::NAN, 0.0, 0.0), None);
        assert_eq!(map(&DriveConfig::TB3_BURGER, 0.1, 0.0, f64::INFINITY), None);
    }
}
