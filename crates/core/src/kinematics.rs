//! Differential-drive mapping for the TurtleBot3: the planar velocity of the sensor point
//! (offset `d` ahead of the axle) to a body twist and wheel speeds, with saturation that keeps
//! the direction of motion. The geometry, limits and planar types themselves live in
//! `lightseek-tb3` and are re-exported here, so `lightseek_core::DiffDriveGeometry` keeps working.

pub use lightseek_tb3::{DiffDriveGeometry, DriveLimits, Twist, WheelSpeeds, twist_to_wheels, wheels_to_twist};

/// A command that is safe to send: finite and within the limits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DriveCommand {
    /// The body twist after saturation (what the robot is asked to do).
    pub twist: Twist,
    /// The same command as wheel speeds, with the geometry it was computed for.
    pub wheels: WheelSpeeds,
    /// The factor the demand was scaled by (1 = within limits, 0 = refused).
    pub scale: f64,
    /// The demand's largest ratio to its limit (> 1 means it had to be scaled down).
    pub demand_ratio: f64,
    /// The demand was non-finite and replaced by a stop.
    pub refused: bool,
}

/// The body twist that moves the offset point with planar velocity `(ux, uy)`:
/// `v = cos th ux + sin th uy`, `Om = (-sin th ux + cos th uy) / d`.
pub fn offset_point_twist(ux_mps: f64, uy_mps: f64, theta_rad: f64, offset_m: f64) -> Twist {
    let (s, c) = theta_rad.sin_cos();
    Twist { linear_mps: c * ux_mps + s * uy_mps, angular_radps: (-s * ux_mps + c * uy_mps) / offset_m }
}

/// Scales the demanded twist by the largest factor `<= 1` that respects every limit, so the
/// robot moves in the demanded direction, only slower. A non-finite demand becomes a stop.
pub fn saturate(demand: Twist, g: &DiffDriveGeometry, limits: &DriveLimits) -> DriveCommand {
    if !(demand.linear_mps.is_finite() && demand.angular_radps.is_finite()) {
        return DriveCommand { refused: true, ..DriveCommand::default() };
    }
    let wheels = twist_to_wheels(demand, g);
    let ratio = [
        demand.linear_mps.abs() / limits.max_linear_mps,
        demand.angular_radps.abs() / limits.max_angular_radps,
        wheels.left_radps.abs() / limits.max_wheel_radps,
        wheels.right_radps.abs() / limits.max_wheel_radps,
    ]
    .into_iter()
    .fold(0.0_f64, f64::max);
    if !ratio.is_finite() {
        return DriveCommand { refused: true, ..DriveCommand::default() };
    }
    let scale = if ratio > 1.0 { 1.0 / ratio } else { 1.0 };
    let twist = Twist { linear_mps: demand.linear_mps * scale, angular_radps: demand.angular_radps * scale };
    DriveCommand { twist, wheels: twist_to_wheels(twist, g), scale, demand_ratio: ratio, refused: false }
}

/// The whole mapping: planar sensor-point velocity and heading to a safe wheel command.
pub fn drive_command(
    ux_mps: f64,
    uy_mps: f64,
    theta_rad: f64,
    g: &DiffDriveGeometry,
    limits: &DriveLimits,
) -> DriveCommand {
    saturate(offset_point_twist(ux_mps, uy_mps, theta_rad, g.sensor_offset_m), g, limits)
}
