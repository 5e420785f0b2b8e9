//! The plants: the point integrates exactly, the Burger drives arcs, lags, clamps and counts ticks.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use lightseek_world::{HolonomicPoint, InvalidValue, Pose, Tb3Plant, Tb3PlantParams};
use nalgebra::Vector2;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Burger geometry without actuator lag, so wheel speeds equal the (clamped) commands.
fn instant() -> Tb3PlantParams {
    Tb3PlantParams { lag_tau_s: 0.0, ..Tb3PlantParams::default() }
}

fn run(plant: &mut Tb3Plant, seconds: f64, dt_s: f64, left: f64, right: f64) {
    let n = (seconds / dt_s).round() as usize;
    for _ in 0..n {
        plant.step(dt_s, left, right);
    }
}

#[test]
fn holonomic_point_integrates_velocity() {
    let mut p = HolonomicPoint::new(2.0, 2.0);
    for _ in 0..1000 {
        p.step(0.001, 0.5, -0.2);
    }
    assert!(close(p.position().x, 2.5, 1e-12));
    assert!(close(p.position().y, 1.8, 1e-12));
    // Bad inputs change nothing.
    p.step(0.001, f64::NAN, f64::INFINITY);
    p.step(-1.0, 1.0, 1.0);
    p.step(f64::NAN, 1.0, 1.0);
    assert!(close(p.position().x, 2.5, 1e-12) && close(p.position().y, 1.8, 1e-12));
}

#[test]
fn burger_defaults() {
    let d = Tb3PlantParams::default();
    assert_eq!(d.wheel_radius_m, 0.033);
    assert_eq!(d.wheel_separation_m, 0.160);
    assert_eq!(d.sensor_offset_m, 0.10);
    assert_eq!(d.lag_tau_s, 0.05);
    assert_eq!(d.ticks_per_rev, 4096);
    // 265 * 0.229 rpm = 60.685 rpm = 6.3549 rad/s.
    assert!(close(d.max_wheel_radps, 6.3549, 1e-4));
    assert!(close(lightseek_tb3::RADPS_PER_VELOCITY_UNIT, 0.023981, 1e-6));
    assert!(d.validate().is_ok());
}

#[test]
fn straight_line_covers_r_w_t() {
    let mut p = Tb3Plant::new(instant(), Pose::new(0.5, -0.5, 0.0)).unwrap();
    run(&mut p, 2.0, 0.001, 5.0, 5.0);
    // 0.033 m * 5 rad/s * 2 s
    let pose = p.pose();
    assert!(close(pose.x_m, 0.5 + 0.33, 1e-12), "{pose:?}");
    assert!(close(pose.y_m, -0.5, 1e-12));
    assert_eq!(pose.theta_rad, 0.0);
    assert_eq!(p.body_velocity(), (0.165, 0.0));

    // Heading +90 degrees drives along +y.
    let mut p = Tb3Plant::new(instant(), Pose::new(0.0, 0.0, FRAC_PI_2)).unwrap();
    run(&mut p, 1.0, 0.001, 4.0, 4.0);
    assert!(close(p.pose().x_m, 0.0, 1e-12));
    assert!(close(p.pose().y_m, 0.132, 1e-12));
}

#[test]
fn spinning_in_place_turns_two_w_r_t_over_l() {
    let mut p = Tb3Plant::new(instant(), Pose::new(1.0, 1.0, 0.0)).unwrap();
    run(&mut p, 1.0, 0.001, -3.0, 3.0);
    // 2 * 3 rad/s * 0.033 m * 1 s / 0.16 m
    assert!(close(p.heading_unwrapped_rad(), 1.2375, 1e-12));
    assert!(close(p.pose().x_m, 1.0, 1e-15) && close(p.pose().y_m, 1.0, 1e-15));
    // The sensor, 0.1 m ahead of the axle, swings around it.
    let s = p.sensor_point();
    assert!(close(s.x, 1.0 + 0.1 * 1.2375_f64.cos(), 1e-12));
    assert!(close(s.y, 1.0 + 0.1 * 1.2375_f64.sin(), 1e-12));

    // Keep spinning to 3 pi / 2 in total: the pose heading wraps, the unwrapped one does not.
    let mut p = Tb3Plant::new(instant(), Pose::new(0.0, 0.0, 0.0)).unwrap();
    let omega = 2.0 * 3.0 * 0.033 / 0.16;
    let t = 1.5 * PI / omega;
    let n = 10_000;
    for _ in 0..n {
        p.step(t / n as f64, -3.0, 3.0);
    }
    assert!(close(p.heading_unwrapped_rad(), 1.5 * PI, 1e-9));
    assert!(close(p.pose().theta_rad, -FRAC_PI_2, 1e-9));
}

#[test]
fn circle_of_known_radius_closes() {
    // R = L/2 (wr + wl) / (wr - wl) = 0.08 * 6 / 2 = 0.24 m, omega = r (wr - wl) / L.
    let (wl, wr) = (2.0, 4.0);
    let radius_m = 0.24;
    let omega = 0.033 * (wr - wl) / 0.16;
    let period_s = TAU / omega;
    let n = 15_000;
    let dt_s = period_s / n as f64;
    let mut p = Tb3Plant::new(instant(), Pose::new(0.0, 0.0, 0.0)).unwrap();
    // Turning left from heading 0: centre at (0, R).
    let centre = Vector2::new(0.0, radius_m);
    let mut max_err = 0.0_f64;
    for _ in 0..n {
        p.step(dt_s, wl, wr);
        let r = (Vector2::new(p.pose().x_m, p.pose().y_m) - centre).norm();
        max_err = max_err.max((r - radius_m).abs());
    }
    assert!(max_err < 1e-12, "radius error {max_err}");
    let pose = p.pose();
    assert!(close(pose.x_m, 0.0, 1e-10) && close(pose.y_m, 0.0, 1e-10), "{pose:?}");
    assert!(close(p.heading_unwrapped_rad(), TAU, 1e-10));
}

#[test]
fn arc_integration_is_exact_for_constant_wheel_speeds() {
    let mut coarse = Tb3Plant::new(instant(), Pose::new(0.1, 0.2, 0.3)).unwrap();
    let mut fine = coarse.clone();
    coarse.step(1.0, 1.0, 5.0);
    run(&mut fine, 1.0, 0.001, 1.0, 5.0);
    let (a, b) = (coarse.pose(), fine.pose());
    assert!(close(a.x_m, b.x_m, 1e-12) && close(a.y_m, b.y_m, 1e-12), "{a:?} {b:?}");
    assert!(close(a.theta_rad, b.theta_rad, 1e-12));
}

#[test]
fn lag_reaches_63_percent_at_tau() {
    let params = Tb3PlantParams::default();
    let tau = params.lag_tau_s;
    let mut p = Tb3Plant::new(params, Pose::default()).unwrap();
    run(&mut p, tau, 0.001, 5.0, -2.0);
    let (l, r) = p.wheel_speeds_radps();
    let frac = 1.0 - (-1.0_f64).exp(); // 0.632
    assert!(close(l, 5.0 * frac, 1e-12), "{l}");
    assert!(close(r, -2.0 * frac, 1e-12), "{r}");
    assert!(close(l / 5.0, 0.632, 1e-3));
    // Wheel angle is the exact integral: c (t - tau (1 - e^-t/tau)) = c tau e^-1.
    let (al, _) = p.wheel_angles_rad();
    assert!(close(al, 5.0 * tau * (-1.0_f64).exp(), 1e-12), "{al}");

    // The discretisation is exact, so one 50 ms step lands on the same speed.
    let mut one = Tb3Plant::new(params, Pose::default()).unwrap();
    one.step(tau, 5.0, -2.0);
    assert!(close(one.wheel_speeds_radps().0, l, 1e-12));
    assert!(close(one.wheel_angles_rad().0, al, 1e-12));

    // Releasing the command decays back the same way.
    run(&mut p, 1.0, 0.001, 0.0, 0.0);
    assert!(close(p.wheel_speeds_radps().0, 5.0 * frac * (-20.0_f64).exp(), 1e-12));
}

#[test]
fn commands_are_clamped_to_the_wheel_limit() {
    let mut p = Tb3Plant::new(instant(), Pose::default()).unwrap();
    let max = Tb3PlantParams::default().max_wheel_radps;
    p.step(0.001, 100.0, -100.0);
    assert_eq!(p.wheel_speeds_radps(), (max, -max));
    assert_eq!(p.present_velocity_raw(), (265, -265));
    // Non-finite commands stop the wheel rather than poisoning the state.
    p.step(0.001, f64::NAN, f64::NEG_INFINITY);
    assert_eq!(p.wheel_speeds_radps(), (0.0, 0.0));
    assert!(p.pose().x_m.is_finite());

    let mut lagged = Tb3Plant::new(Tb3PlantParams::default(), Pose::default()).unwrap();
    run(&mut lagged, 2.0, 0.001, 50.0, 50.0);
    assert!(close(lagged.wheel_speeds_radps().0, max, 1e-12));
    // v = r * w_max = 0.2097 m/s, near the Burger's 0.22 m/s.
    assert!(close(lagged.body_velocity().0, 0.033 * max, 1e-12));
}

#[test]
fn present_velocity_quantised_to_0229_rpm() {
    let mut p = Tb3Plant::new(instant(), Pose::default()).unwrap();
    // 1 rad/s = 41.70 units, 2.5 units = 0.05995 rad/s
    p.step(0.001, 1.0, 2.5 * lightseek_tb3::RADPS_PER_VELOCITY_UNIT - 1e-9);
    assert_eq!(p.present_velocity_raw(), (42, 2));
    p.step(0.001, -1.0, 2.5 * lightseek_tb3::RADPS_PER_VELOCITY_UNIT + 1e-9);
    assert_eq!(p.present_velocity_raw(), (-42, 3));
}

#[test]
fn encoder_counts_4096_per_revolution() {
    let mut p = Tb3Plant::new(instant(), Pose::default()).unwrap();
    run(&mut p, 1.0, 0.001, TAU, -TAU);
    assert_eq!(p.encoder_ticks(), (4096, -4096));
    run(&mut p, 0.5, 0.001, TAU, -TAU);
    assert_eq!(p.encoder_ticks(), (6144, -6144));
    // Half a tick on either side of a tick boundary.
    p.set_wheel_angles_rad(TAU * 10.4 / 4096.0, TAU * 10.6 / 4096.0);
    assert_eq!(p.encoder_ticks(), (10, 11));
}

#[test]
fn encoder_wraps_like_an_i32_register() {
    let tick_rad = TAU / 4096.0;
    let mut p = Tb3Plant::new(instant(), Pose::default()).unwrap();
    p.set_wheel_angles_rad(f64::from(i32::MAX) * tick_rad, f64::from(i32::MIN) * tick_rad);
    assert_eq!(p.encoder_ticks(), (i32::MAX, i32::MIN));
    // Advance each wheel by one tick over 1 ms: one wraps up, the other down.
    let w = tick_rad / 0.001;
    p.step(0.001, w, -w);
    assert_eq!(p.encoder_ticks(), (i32::MIN, i32::MAX));
}

#[test]
fn sensor_point_sits_ahead_of_the_axle() {
    let p = Tb3Plant::new(Tb3PlantParams::default(), Pose::new(1.0, 2.0, FRAC_PI_2)).unwrap();
    let s = p.sensor_point();
    assert!(close(s.x, 1.0, 1e-15) && close(s.y, 2.1, 1e-15), "{s:?}");
}

#[test]
fn bad_params_are_named() {
    let bad = Tb3PlantParams { wheel_radius_m: 0.0, ..Tb3PlantParams::default() };
    assert_eq!(bad.validate(), Err(InvalidValue::new("wheel_radius_m", 0.0, "must be positive")));
    let bad = Tb3PlantParams { lag_tau_s: -0.1, ..Tb3PlantParams::default() };
    assert_eq!(bad.validate().unwrap_err().key(), "lag_tau_s");
    let bad = Tb3PlantParams { ticks_per_rev: 0, ..Tb3PlantParams::default() };
    assert_eq!(bad.validate().unwrap_err().key(), "ticks_per_rev");
    let bad = Tb3PlantParams { max_wheel_radps: f64::INFINITY, ..Tb3PlantParams::default() };
    assert_eq!(bad.validate().unwrap_err().rule, "must be finite");
    let e = Tb3Plant::new(Tb3PlantParams::default(), Pose::new(0.0, f64::NAN, 0.0)).unwrap_err();
    assert_eq!(e.key(), "y_m");
}

#[test]
fn params_parse_from_toml_with_defaults() {
    let p: Tb3PlantParams = toml::from_str("lag_tau_s = 0.02\nsensor_offset_m = 0.05").unwrap();
    assert_eq!(p.lag_tau_s, 0.02);
    assert_eq!(p.sensor_offset_m, 0.05);
    assert_eq!(p.wheel_radius_m, 0.033);
    assert!(toml::from_str::<Tb3PlantParams>("wheel_radius = 0.03").is_err());
}
