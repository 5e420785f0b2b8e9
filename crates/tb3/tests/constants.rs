//! The Burger's derived constants against the figures the ROBOTIS sources print.

use lightseek_tb3::*;

// The teleop limit on a wheel (0.22 / 0.033 = 6.67 rad/s) is above the XL430's, so straight
// ahead the wheel limit binds first.
const _: () = assert!(MAX_LINEAR_MPS / WHEEL_RADIUS_M > MAX_WHEEL_RADPS);

#[test]
fn derived_limits_match_the_published_figures() {
    assert!((MAX_WHEEL_RADPS - 6.354_92).abs() < 1e-5, "{MAX_WHEEL_RADPS}");
    assert!((OPENCR_MAX_LINEAR_MPS - 0.210_8).abs() < 1e-4, "{OPENCR_MAX_LINEAR_MPS}");
    assert!((OPENCR_MAX_ANGULAR_RADPS - 2.635).abs() < 1e-3, "{OPENCR_MAX_ANGULAR_RADPS}");
}

#[test]
fn twist_and_wheels_are_inverse() {
    let g = DiffDriveGeometry::TB3_BURGER;
    let t = Twist { linear_mps: 0.1, angular_radps: -0.7 };
    let back = wheels_to_twist(twist_to_wheels(t, &g), &g);
    assert!((back.linear_mps - t.linear_mps).abs() < 1e-15);
    assert!((back.angular_radps - t.angular_radps).abs() < 1e-15);
}

#[test]
fn limits_within_the_robot() {
    let robot = DriveLimits::TB3_BURGER;
    assert!(robot.within(&robot));
    let wide = DriveLimits { max_linear_mps: 0.3, ..robot };
    assert!(!wide.within(&robot));
    let nan = DriveLimits { max_angular_radps: f64::NAN, ..robot };
    assert!(!nan.within(&robot));
}

#[test]
fn motor_kind_round_trips_through_its_name_and_toml() {
    for k in MotorKind::ALL {
        assert_eq!(k.name().parse::<MotorKind>(), Ok(k));
        #[derive(serde::Deserialize)]
        struct F {
            motor: MotorKind,
        }
        let f: F = toml::from_str(&format!("motor = \"{k}\"")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(f.motor, k);
    }
    assert!("dynamixel".parse::<MotorKind>().is_err());
}

#[test]
fn a_limit_may_tighten_never_widen_and_the_error_names_the_field() {
    use lightseek_tb3::{DriveLimits, LimitError};
    let robot = DriveLimits::TB3_BURGER;
    let slow = DriveLimits { max_linear_mps: 0.15, max_angular_radps: 2.0, max_wheel_radps: 5.0 };
    assert_eq!(slow.check_tightens(&robot), Ok(()));
    let wide = DriveLimits { max_angular_radps: 3.0, ..robot };
    let e = wide.check_tightens(&robot).unwrap_err();
    assert_eq!(e, LimitError { field: "max_angular_radps", value: 3.0, max: 2.84 });
    assert_eq!(
        e.to_string(),
        "must be <= 2.84, the TurtleBot3 Burger's limit (a config may tighten it, never widen it)"
    );
    let zero = DriveLimits { max_wheel_radps: 0.0, ..robot };
    let e = zero.check_tightens(&robot).unwrap_err();
    assert_eq!((e.field, e.to_string()), ("max_wheel_radps", "must be finite and > 0".to_owned()));
    // A rounded-up XL430 limit is wider than the exact 265 x 0.229 rpm.
    assert!(DriveLimits { max_wheel_radps: 6.355, ..robot }.check_tightens(&robot).is_err());
}
