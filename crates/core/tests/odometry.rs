//! Dead reckoning from wrapping encoder ticks.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::{DiffDriveGeometry, Odometry, Pose, wrap_angle};

const G: DiffDriveGeometry = DiffDriveGeometry::TB3_BURGER;

#[test]
fn straight_line_one_revolution() {
    let mut o = Odometry::new(G, 4096, Pose::default());
    o.update(0, 0);
    let p = o.update(4096, 4096);
    assert!((p.x_m - std::f64::consts::TAU * 0.033).abs() < 1e-12);
    assert!(p.y_m.abs() < 1e-12 && p.theta_rad.abs() < 1e-12);
}

#[test]
fn spin_in_place() {
    let mut o = Odometry::new(G, 4096, Pose::default());
    o.update(0, 0);
    // Each wheel travels a quarter of the circle of radius L/2: a quarter turn.
    let ticks = (0.25 * std::f64::consts::PI * 0.160 / (std::f64::consts::TAU * 0.033) * 4096.0) as i32;
    let p = o.update(-ticks, ticks);
    assert!((p.theta_rad - std::f64::consts::FRAC_PI_2).abs() < 2e-3, "{}", p.theta_rad);
    assert!(p.x_m.abs() < 1e-9 && p.y_m.abs() < 1e-9);
}

#[test]
fn tick_counter_wrap_is_a_small_step() {
    let mut o = Odometry::new(G, 4096, Pose::default());
    o.update(i32::MAX - 10, i32::MAX - 10);
    let p = o.update(i32::MIN + 9, i32::MIN + 9);
    let expected = 20.0 / 4096.0 * std::f64::consts::TAU * 0.033;
    assert!((p.x_m - expected).abs() < 1e-12, "{}", p.x_m);
}

#[test]
fn angles_wrap_to_pi() {
    assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    assert!((wrap_angle(7.0) - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
}
