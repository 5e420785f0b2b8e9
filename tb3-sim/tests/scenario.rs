//! The world built from a preset: the sensor point starts at the preset's start.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_tb3_sim::scenario::{ScenarioError, build};
use lightseek_world::Plant;

#[test]
fn sensor_starts_at_the_preset_start_with_its_or_the_given_heading() {
    let s = build("tb3", None, None).expect("tb3 preset");
    let p = s.world.plant().sensor_point();
    assert!((p.x - 2.0).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
    assert!((s.sensor_rate_hz - 50.0).abs() < 1e-9);
    assert_eq!(s.seed, 1);

    let s = build("tb3", Some(42), Some(std::f64::consts::FRAC_PI_2)).expect("tb3 preset");
    assert_eq!(s.seed, 42);
    let Plant::Tb3(plant) = s.world.plant() else { panic!("tb3 plant") };
    assert!((plant.pose().theta_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    let p = plant.sensor_point();
    assert!((p.x - 2.0).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
    assert!((plant.pose().y_m + s.params.sensor_offset_m).abs() < 1e-12, "axle behind the sensor");
}

#[test]
fn holonomic_and_unknown_presets_are_refused() {
    assert!(matches!(build("seed-sim", None, None), Err(ScenarioError::NotTb3 { .. })));
    let e = build("no-such-preset", None, None).expect_err("unknown");
    assert!(e.to_string().contains("no-such-preset"), "{e}");
}
