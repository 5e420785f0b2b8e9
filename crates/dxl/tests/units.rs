//! Raw control-table values <-> SI units, rounding and saturation.

use core::f64::consts::{PI, TAU};

use lightseek_dxl::units::{
    UnitError, angular_radps_to_cmd, cmd_to_angular_radps, cmd_to_linear_mps, linear_mps_to_cmd,
    opencr_velocity_command, parse_opencr_velocity_command, rad_to_ticks, radps_to_velocity_raw, ticks_to_rad,
    velocity_raw_to_radps,
};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn velocity_unit_is_0_229_rpm() {
    // 265 units (XL430 default limit) = 60.685 rpm = 6.3550 rad/s.
    assert!(close(velocity_raw_to_radps(265), 265.0 * 0.229 * TAU / 60.0));
    assert!((velocity_raw_to_radps(265) - 6.3550).abs() < 1e-4);
    assert_eq!(radps_to_velocity_raw(6.355), Ok(265));
    assert_eq!(radps_to_velocity_raw(-6.355), Ok(-265));
    assert_eq!(radps_to_velocity_raw(0.0), Ok(0));
    for raw in [-1000, -1, 0, 1, 41, 265, 1023] {
        assert_eq!(radps_to_velocity_raw(velocity_raw_to_radps(raw)), Ok(raw));
    }
}

#[test]
fn ticks_are_4096_per_revolution() {
    assert!(close(ticks_to_rad(4096), TAU));
    assert!(close(ticks_to_rad(-2048), -PI));
    assert_eq!(rad_to_ticks(PI / 2.0), Ok(1024));
    assert_eq!(rad_to_ticks(TAU / 4096.0 * 0.49), Ok(0));
    assert_eq!(rad_to_ticks(TAU / 4096.0 * 0.5), Ok(1));
    assert_eq!(rad_to_ticks(-TAU / 4096.0 * 0.5), Ok(-1));
}

#[test]
fn opencr_commands_are_hundredths() {
    assert_eq!(linear_mps_to_cmd(0.2108), Ok(21));
    assert_eq!(linear_mps_to_cmd(0.215), Ok(22));
    assert_eq!(linear_mps_to_cmd(-0.22), Ok(-22));
    assert_eq!(angular_radps_to_cmd(2.635), Ok(264));
    assert_eq!(angular_radps_to_cmd(-2.84), Ok(-284));
    assert!(close(cmd_to_linear_mps(21), 0.21));
    assert!(close(cmd_to_angular_radps(-284), -2.84));
}

#[test]
fn saturates_and_rejects_non_finite() {
    assert_eq!(linear_mps_to_cmd(1e12), Ok(i32::MAX));
    assert_eq!(linear_mps_to_cmd(-1e12), Ok(i32::MIN));
    assert_eq!(radps_to_velocity_raw(1e300), Ok(i32::MAX));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(linear_mps_to_cmd(bad), Err(UnitError::NonFinite));
        assert_eq!(angular_radps_to_cmd(bad), Err(UnitError::NonFinite));
        assert_eq!(radps_to_velocity_raw(bad), Err(UnitError::NonFinite));
        assert_eq!(rad_to_ticks(bad), Err(UnitError::NonFinite));
    }
}

#[test]
fn velocity_command_payload_layout() {
    let payload = opencr_velocity_command(0.1, -1.5).expect("finite");
    assert_eq!(payload[..4], 10i32.to_le_bytes());
    assert_eq!(payload[4..20], [0u8; 16]);
    assert_eq!(payload[20..], (-150i32).to_le_bytes());
    assert_eq!(parse_opencr_velocity_command(&payload), Some((10, -150)));
    assert_eq!(parse_opencr_velocity_command(&payload[..23]), None);
    assert_eq!(opencr_velocity_command(f64::NAN, 0.0), Err(UnitError::NonFinite));
}
