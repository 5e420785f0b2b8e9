//! `[controller]` validation: every error names the dotted key, limits may tighten the
//! Burger's but never widen them, and the defaults are the Burger and 3 sample periods.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_config::InvalidValue;
use lightseek_control::{ControllerConfig, DriveConfig, presets};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits};

/// A file that holds only `[controller]`: the tb3 gains, no drive section.
const INLINE: &str = r#"
[controller]
dt_s = 0.01
sample_period_s = 0.02

[controller.esc]
design = "gekf"
omega_radps = 2.0
c = 3.0
a0 = [0.08, 0.08]
lambda_per_s = [0.02, 0.02]
alpha = [0.02, 0.02]
a_max = 1.0
grad_lpf_tau_s = 0.0
objective = { kind = "log", floor = 1.0 }
hpf = { enabled = true, h_radps = [2.0, 2.0], init = "steady-state" }

[controller.gekf]
model = "consistent"
p0 = 4.0
q = 0.05
r = 0.01
n_substeps = 10
p_max = 1e6
max_interval_fraction = 0.25
"#;

fn inline() -> ControllerConfig {
    presets::parse_controller("inline", INLINE).unwrap()
}

fn err_key(cfg: &ControllerConfig) -> String {
    let e: InvalidValue = cfg.validate().unwrap_err();
    assert!(e.to_string().contains(&e.key), "{e}");
    e.key
}

fn with_limits(limits: DriveLimits) -> ControllerConfig {
    let mut cfg = inline();
    cfg.drive = DriveConfig::DiffDrive { geometry: DiffDriveGeometry::TB3_BURGER, limits, ticks_per_rev: 4096 };
    cfg
}

#[test]
fn defaults_are_the_burger_and_three_sample_periods() {
    let cfg = inline();
    assert_eq!(cfg.drive, DriveConfig::TB3_BURGER);
    assert_eq!(cfg.sample_timeout_s, None);
    assert_eq!(cfg.frozen_timeout_s, 1.0);
    let valid = cfg.validate().unwrap();
    assert_eq!(valid.sample_timeout_ns(), 60_000_000);
    assert_eq!(valid.frozen_timeout_ns(), 1_000_000_000);
    assert_eq!(valid.dt_s(), 0.01);
    assert_eq!(valid.sample_period_s(), 0.02);
    assert_eq!(valid.params().esc, cfg.esc);
    assert_eq!(valid.config(), &cfg);
}

#[test]
fn core_rules_are_reported_under_controller() {
    let mut cfg = inline();
    cfg.esc.c = -1.0;
    assert_eq!(err_key(&cfg), "controller.esc.c");
    let mut cfg = inline();
    cfg.gekf.r = 0.0;
    assert_eq!(err_key(&cfg), "controller.gekf.r");
    let mut cfg = inline();
    cfg.dt_s = 0.5; // far beyond a tenth of the 3.1 s dither period
    assert_eq!(err_key(&cfg), "controller.dt_s");
    let mut cfg = inline();
    cfg.sample_period_s = 0.005; // faster than the tick
    assert_eq!(err_key(&cfg), "controller.sample_period_s");
}

#[test]
fn timeouts_are_checked() {
    let mut cfg = inline();
    cfg.sample_timeout_s = Some(-0.1);
    assert_eq!(err_key(&cfg), "controller.sample_timeout_s");
    cfg.sample_timeout_s = Some(f64::NAN);
    assert_eq!(err_key(&cfg), "controller.sample_timeout_s");
    let mut cfg = inline();
    cfg.frozen_timeout_s = -1.0;
    assert_eq!(err_key(&cfg), "controller.frozen_timeout_s");
    cfg.frozen_timeout_s = 0.0;
    assert_eq!(cfg.validate().unwrap().frozen_timeout_ns(), 0, "0 turns the frozen check off");
    let mut cfg = inline();
    cfg.sample_timeout_s = Some(0.25);
    assert_eq!(cfg.validate().unwrap().sample_timeout_ns(), 250_000_000);
}

#[test]
fn limits_may_tighten_the_burger_but_never_widen_it() {
    let b = DriveLimits::TB3_BURGER;
    let tight = DriveLimits { max_linear_mps: 0.1, max_angular_radps: 1.0, max_wheel_radps: 3.0 };
    assert!(with_limits(tight).validate().is_ok());
    assert!(with_limits(b).validate().is_ok(), "the Burger's own limits are allowed");
    for (limits, key) in [
        (DriveLimits { max_linear_mps: 0.3, ..b }, "controller.drive.limits.max_linear_mps"),
        (DriveLimits { max_angular_radps: 3.0, ..b }, "controller.drive.limits.max_angular_radps"),
        // The old presets' rounded 6.355 is above the exact 265 x 0.229 rpm = 6.35492 rad/s.
        (DriveLimits { max_wheel_radps: 6.355, ..b }, "controller.drive.limits.max_wheel_radps"),
        (DriveLimits { max_linear_mps: 0.0, ..b }, "controller.drive.limits.max_linear_mps"),
        (DriveLimits { max_angular_radps: f64::INFINITY, ..b }, "controller.drive.limits.max_angular_radps"),
        (DriveLimits { max_wheel_radps: f64::NAN, ..b }, "controller.drive.limits.max_wheel_radps"),
    ] {
        let cfg = with_limits(limits);
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.key, key, "{limits:?}: {e}");
    }
    let e = with_limits(DriveLimits { max_linear_mps: 0.3, ..b }).validate().unwrap_err();
    assert!(e.to_string().contains("Burger"), "{e}");
}

#[test]
fn geometry_must_be_finite_and_positive() {
    let g = DiffDriveGeometry::TB3_BURGER;
    for (geometry, key) in [
        (DiffDriveGeometry { wheel_radius_m: 0.0, ..g }, "controller.drive.geometry.wheel_radius_m"),
        (DiffDriveGeometry { wheel_separation_m: -0.16, ..g }, "controller.drive.geometry.wheel_separation_m"),
        (DiffDriveGeometry { sensor_offset_m: 0.0, ..g }, "controller.drive.geometry.sensor_offset_m"),
        (DiffDriveGeometry { sensor_offset_m: f64::NAN, ..g }, "controller.drive.geometry.sensor_offset_m"),
    ] {
        let mut cfg = inline();
        cfg.drive = DriveConfig::DiffDrive { geometry, limits: DriveLimits::TB3_BURGER, ticks_per_rev: 4096 };
        assert_eq!(err_key(&cfg), key);
    }
    let mut cfg = inline();
    cfg.drive = DriveConfig::DiffDrive {
        geometry: DiffDriveGeometry { sensor_offset_m: 0.05, ..g },
        limits: DriveLimits::TB3_BURGER,
        ticks_per_rev: 0,
    };
    assert_eq!(err_key(&cfg), "controller.drive.ticks_per_rev");
}

#[test]
fn drive_table_parses_both_kinds_with_burger_defaults() {
    let text = format!("{INLINE}\n[controller.drive]\nkind = \"holonomic\"\n");
    let cfg = presets::parse_controller("t", &text).unwrap();
    assert!(cfg.drive.is_holonomic());
    assert!(cfg.validate().is_ok());

    let text = format!(
        "{INLINE}\n[controller.drive]\nkind = \"diff-drive\"\n\
         limits = {{ max_linear_mps = 0.15, max_angular_radps = 2.0, max_wheel_radps = 5.0 }}\n"
    );
    let cfg = presets::parse_controller("t", &text).unwrap();
    let DriveConfig::DiffDrive { geometry, limits, ticks_per_rev } = cfg.drive else { panic!("{:?}", cfg.drive) };
    assert_eq!(geometry, DiffDriveGeometry::TB3_BURGER);
    assert_eq!(limits.max_linear_mps, 0.15);
    assert_eq!(ticks_per_rev, 4096);

    let text = format!("{INLINE}\n[controller.drive]\nkind = \"diff-drive\"\nticks_per_rev = 1024\n");
    let cfg = presets::parse_controller("t", &text).unwrap();
    assert!(matches!(cfg.drive, DriveConfig::DiffDrive { ticks_per_rev: 1024, .. }));
}

#[test]
fn unknown_keys_inside_controller_are_refused() {
    for (extra, needle) in [
        ("[controller.drive]\nkind = \"holonomic\"\nstart = [1.0, 2.0]\n", "start"),
        ("[controller.drive]\nkind = \"diff-drive\"\nwheel_radius_m = 0.03\n", "wheel_radius_m"),
        ("[controller.drive]\nkind = \"tank\"\n", "tank"),
    ] {
        let text = format!("{INLINE}\n{extra}");
        let e = presets::parse_controller("t", &text).unwrap_err();
        assert!(e.to_string().contains(needle), "{extra}: {e}");
    }
    let text = INLINE.replace("sample_period_s = 0.02", "sample_period_s = 0.02\nsample_rate_hz = 50.0");
    let e = presets::parse_controller("t", &text).unwrap_err();
    assert!(e.to_string().contains("sample_rate_hz"), "{e}");
    let text = INLINE.replace("c = 3.0", "c = 3.0\ncc = 1.0");
    let e = presets::parse_controller("t", &text).unwrap_err();
    assert!(e.to_string().contains("cc"), "{e}");
}

#[test]
fn round_trips_through_toml() {
    let cfg = inline();
    let text = toml::to_string(&cfg).unwrap();
    let back: ControllerConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, cfg);
}
