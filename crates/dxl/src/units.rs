//! Conversions between raw control-table integers and SI units, shared by the host (which
//! turns commands into raw values) and the emulators (which turn them back).
//!
//! Raw-from-SI conversions round to nearest, saturate at the `i32` range, and reject NaN and
//! infinities, so a bad float upstream can never become a wrapped-around wheel command.

use core::f64::consts::TAU;

/// The velocity unit, ticks and OpenCR command scale are the robot's, defined once in
/// `lightseek-tb3` and re-exported here for the codec's users.
pub use lightseek_tb3::{OPENCR_CMD_SCALE, RADPS_PER_VELOCITY_UNIT, RPM_PER_VELOCITY_UNIT, TICKS_PER_REV};

const RAD_PER_TICK: f64 = TAU / TICKS_PER_REV as f64;

/// A value that has no raw representation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum UnitError {
    /// NaN or an infinity.
    #[error("value is not finite")]
    NonFinite,
}

/// Rounds half away from zero and saturates at the `i32` range (no `f64::round` in `core`).
fn round_saturating(value: f64) -> Result<i32, UnitError> {
    if !value.is_finite() {
        return Err(UnitError::NonFinite);
    }
    if value >= f64::from(i32::MAX) {
        return Ok(i32::MAX);
    }
    if value <= f64::from(i32::MIN) {
        return Ok(i32::MIN);
    }
    // In range, so truncation is exact and the fraction is computed without error.
    let truncated = value as i32;
    let fraction = value - f64::from(truncated);
    Ok(if fraction >= 0.5 {
        truncated + 1
    } else if fraction <= -0.5 {
        truncated - 1
    } else {
        truncated
    })
}

/// Raw velocity (0.229 rpm units) to rad/s.
#[must_use]
pub fn velocity_raw_to_radps(raw: i32) -> f64 {
    f64::from(raw) * RADPS_PER_VELOCITY_UNIT
}

/// rad/s to raw velocity (0.229 rpm units), rounded to nearest.
///
/// # Errors
/// [`UnitError::NonFinite`].
pub fn radps_to_velocity_raw(speed_radps: f64) -> Result<i32, UnitError> {
    round_saturating(speed_radps / RADPS_PER_VELOCITY_UNIT)
}

/// Encoder ticks (4096 per revolution) to radians.
#[must_use]
pub fn ticks_to_rad(ticks: i32) -> f64 {
    f64::from(ticks) * RAD_PER_TICK
}

/// Radians to encoder ticks, rounded to nearest.
///
/// # Errors
/// [`UnitError::NonFinite`].
pub fn rad_to_ticks(angle_rad: f64) -> Result<i32, UnitError> {
    round_saturating(angle_rad / RAD_PER_TICK)
}

/// Forward speed to the OpenCR's `cmd_velocity_linear_x` (m/s x 100).
///
/// # Errors
/// [`UnitError::NonFinite`].
pub fn linear_mps_to_cmd(speed_mps: f64) -> Result<i32, UnitError> {
    round_saturating(speed_mps * OPENCR_CMD_SCALE)
}

/// The OpenCR's `cmd_velocity_linear_*` back to m/s.
#[must_use]
pub fn cmd_to_linear_mps(raw: i32) -> f64 {
    f64::from(raw) / OPENCR_CMD_SCALE
}

/// Turn rate to the OpenCR's `cmd_velocity_angular_z` (rad/s x 100).
///
/// # Errors
/// [`UnitError::NonFinite`].
pub fn angular_radps_to_cmd(rate_radps: f64) -> Result<i32, UnitError> {
    round_saturating(rate_radps * OPENCR_CMD_SCALE)
}

/// The OpenCR's `cmd_velocity_angular_*` back to rad/s.
#[must_use]
pub fn cmd_to_angular_radps(raw: i32) -> f64 {
    f64::from(raw) / OPENCR_CMD_SCALE
}

/// The 24 bytes the host writes at `cmd_velocity_linear_x` (address 150): linear x, four zero
/// fields, angular z, each an i32 little endian.
///
/// # Errors
/// [`UnitError::NonFinite`] if either input is not finite.
pub fn opencr_velocity_command(speed_mps: f64, rate_radps: f64) -> Result<[u8; 24], UnitError> {
    let mut payload = [0u8; 24];
    payload[..4].copy_from_slice(&linear_mps_to_cmd(speed_mps)?.to_le_bytes());
    payload[20..].copy_from_slice(&angular_radps_to_cmd(rate_radps)?.to_le_bytes());
    Ok(payload)
}

/// Splits a 24-byte velocity command into raw (linear x, angular z); `None` for another size.
#[must_use]
pub fn parse_opencr_velocity_command(payload: &[u8]) -> Option<(i32, i32)> {
    let payload: &[u8; 24] = payload.try_into().ok()?;
    let linear = i32::from_le_bytes([payload[0], payload[1], payload[2], payload[3]]);
    let angular = i32::from_le_bytes([payload[20], payload[21], payload[22], payload[23]]);
    Some((linear, angular))
}
