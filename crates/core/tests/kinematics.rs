//! The offset-point mapping, wheel speeds and saturation.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::kinematics::{offset_point_twist, saturate, twist_to_wheels, wheels_to_twist};
use lightseek_core::{DiffDriveGeometry, DriveLimits, Twist, drive_command};

const G: DiffDriveGeometry = DiffDriveGeometry::TB3_BURGER;
const L: DriveLimits = DriveLimits::TB3_BURGER;

#[test]
fn offset_point_moves_with_the_demanded_velocity() {
    for theta in [0.0, 0.7, 2.0, -2.5] {
        let (ux, uy) = (0.05, -0.03);
        let t = offset_point_twist(ux, uy, theta, G.sensor_offset_m);
        // p' = (v cos th - d Om sin th, v sin th + d Om cos th)
        let d = G.sensor_offset_m;
        let px = t.linear_mps * theta.cos() - d * t.angular_radps * theta.sin();
        let py = t.linear_mps * theta.sin() + d * t.angular_radps * theta.cos();
        assert!((px - ux).abs() < 1e-12 && (py - uy).abs() < 1e-12);
    }
}

#[test]
fn wheel_speeds_of_known_twists() {
    let w = twist_to_wheels(Twist { linear_mps: 0.1, angular_radps: 0.0 }, &G);
    assert!((w.left_radps - 0.1 / 0.033).abs() < 1e-12 && w.left_radps == w.right_radps);
    let w = twist_to_wheels(Twist { linear_mps: 0.0, angular_radps: 1.0 }, &G);
    assert!((w.right_radps - 0.08 / 0.033).abs() < 1e-12 && w.left_radps == -w.right_radps);
    let back = wheels_to_twist(twist_to_wheels(Twist { linear_mps: 0.07, angular_radps: -0.4 }, &G), &G);
    assert!((back.linear_mps - 0.07).abs() < 1e-12 && (back.angular_radps + 0.4).abs() < 1e-12);
}

#[test]
fn saturation_keeps_direction_and_limits() {
    for (v, om) in [(1.0, 0.0), (0.0, 10.0), (0.5, -3.0), (-0.3, 1.0), (0.15, 2.0)] {
        let c = saturate(Twist { linear_mps: v, angular_radps: om }, &G, &L);
        assert!(c.scale <= 1.0 && c.scale > 0.0 && !c.refused);
        assert!(c.twist.linear_mps.abs() <= L.max_linear_mps + 1e-12);
        assert!(c.twist.angular_radps.abs() <= L.max_angular_radps + 1e-12);
        assert!(c.wheels.left_radps.abs() <= L.max_wheel_radps + 1e-12);
        assert!(c.wheels.right_radps.abs() <= L.max_wheel_radps + 1e-12);
        // Same direction: the ratio v/om is preserved.
        assert!((c.twist.linear_mps * om - c.twist.angular_radps * v).abs() < 1e-12);
        assert!(c.demand_ratio > 1.0);
    }
    let small = saturate(Twist { linear_mps: 0.05, angular_radps: 0.2 }, &G, &L);
    assert_eq!(small.scale, 1.0);
    assert!(small.demand_ratio < 1.0);
}

#[test]
fn non_finite_demands_become_a_stop() {
    for (v, om) in [(f64::NAN, 0.0), (0.0, f64::INFINITY), (f64::NEG_INFINITY, f64::NAN)] {
        let c = saturate(Twist { linear_mps: v, angular_radps: om }, &G, &L);
        assert!(c.refused);
        assert_eq!((c.wheels.left_radps, c.wheels.right_radps), (0.0, 0.0));
    }
    let c = drive_command(f64::NAN, 0.1, 0.0, &G, &L);
    assert!(c.refused && c.wheels.left_radps == 0.0);
    let c = drive_command(0.1, 0.1, f64::NAN, &G, &L);
    assert!(c.refused && c.wheels.right_radps == 0.0);
}
