//! The point robot through the same tick: the planar demand is the command, the wheel command
//! stays zero, wheel states are ignored, and stale input stops it like the robot.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_control::{Control, DriveConfig, LightReading, WheelReading, presets};
use lightseek_msg::{CommandFlags, TelemetryFlags};

const PERIOD_NS: u64 = 1_000_000;
const SAMPLE_NS: u64 = 10_000_000;

fn sample(seq: u64, t_ns: u64, value_raw: f64) -> LightReading {
    LightReading { seq, t_read_ns: t_ns, value_raw, first_after_reset: false }
}

/// The seed's quadratic along a line, so the controller has something to climb.
fn f(t_ns: u64) -> f64 {
    10.0 - 0.5 * (t_ns as f64 * 1e-9).sin().powi(2)
}

fn holonomic() -> Control {
    let mut cfg = presets::load_controller("seed-sim").unwrap();
    cfg.drive = DriveConfig::Holonomic {};
    Control::new(&cfg.validate().unwrap(), 0)
}

#[test]
fn the_planar_demand_is_the_command() {
    let mut c = holonomic();
    let mut latest = None;
    let mut seq = 0;
    let mut moved = false;
    for k in 1..=2000_u64 {
        let now = k * PERIOD_NS;
        if now.is_multiple_of(SAMPLE_NS) {
            seq += 1;
            latest = Some(sample(seq, now, f(now)));
        }
        let w = WheelReading { seq: k, left_ticks: (k * 100) as i32, ..WheelReading::default() };
        let out = c.tick(now, latest, Some(w), &[]);
        assert!(out.command.is_zero_speed(), "no wheels to command");
        assert_eq!(out.telemetry.theta_rad, 0.0, "wheel states are ignored");
        assert_eq!(out.demand_ratio, 0.0);
        if out.command.flags.contains(CommandFlags::STALE_INPUT) {
            assert_eq!((out.planar.ux_mps, out.planar.uy_mps), (0.0, 0.0));
        } else {
            assert_eq!((out.planar.ux_mps, out.planar.uy_mps), (out.telemetry.ux_mps, out.telemetry.uy_mps));
            assert!(out.planar.ux_mps.is_finite() && out.planar.uy_mps.is_finite());
            moved |= out.planar.ux_mps != 0.0 || out.planar.uy_mps != 0.0;
        }
    }
    assert!(moved);
    assert!(c.odometry_pose().is_none());
    // Silence: stale after 3 sample periods, and the demand is zero.
    let mut stale = false;
    for k in 2001..=2100_u64 {
        let out = c.tick(k * PERIOD_NS, latest, None, &[]);
        if out.telemetry.flags.contains(TelemetryFlags::STALE_INPUT) {
            stale = true;
            assert_eq!((out.planar.ux_mps, out.planar.uy_mps), (0.0, 0.0));
        }
    }
    assert!(stale && c.is_stale());
}

#[test]
fn a_nan_sample_stops_the_point_robot() {
    let mut c = holonomic();
    for k in 1..=50_u64 {
        c.tick(k * SAMPLE_NS, [sample(k, k * SAMPLE_NS, f(k * SAMPLE_NS))], None, &[]);
    }
    let out = c.tick(51 * SAMPLE_NS, [sample(51, 51 * SAMPLE_NS, f64::NAN)], None, &[]);
    assert!(out.command.flags.contains(CommandFlags::FILTER_RESET));
    assert_eq!((out.planar.ux_mps, out.planar.uy_mps), (0.0, 0.0));
}

#[test]
fn a_diff_drive_reports_its_demand_ratio_and_saturation() {
    let mut cfg = presets::load_controller("tb3").unwrap();
    cfg.drive = DriveConfig::TB3_BURGER;
    let mut c = Control::new(&cfg.validate().unwrap(), 0);
    let mut saturated = false;
    for k in 1..=500_u64 {
        let now = k * 10_000_000;
        let out = c.tick(now, [sample(k, now, 100.0 + 20.0 * (now as f64 * 1e-9 * 0.7).sin())], None, &[]);
        let flagged = out.command.flags.contains(CommandFlags::SATURATED);
        assert_eq!(flagged, out.demand_ratio > 1.0, "tick {k}: ratio {}", out.demand_ratio);
        assert_eq!(flagged, out.telemetry.flags.contains(TelemetryFlags::SATURATED));
        saturated |= flagged;
        if !out.command.flags.contains(CommandFlags::STALE_INPUT) {
            assert_eq!((out.planar.ux_mps, out.planar.uy_mps), (out.telemetry.ux_mps, out.telemetry.uy_mps));
        }
    }
    // The tb3 preset's demand peaks at several times the limits early on (presets/tb3.toml).
    assert!(saturated);
    assert!(c.odometry_pose().is_some());
}
