//! Presets load, and bad ones are refused with the key named.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_sim::{Preset, PresetError};

#[test]
fn every_builtin_preset_is_valid() {
    for name in lightseek_control::presets::builtin_names() {
        Preset::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn unknown_preset_lists_the_builtins() {
    let e = Preset::load("nope").unwrap_err().to_string();
    assert!(e.contains("nope") && e.contains("seed-sim") && e.contains("tb3"), "{e}");
}

fn text() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../presets/seed-sim.toml")).unwrap()
}

#[test]
fn bad_values_name_their_key() {
    let cases = [
        ("omega_radps = 30.0", "omega_radps = -1.0", "controller.esc.omega_radps"),
        ("r = 0.5", "r = 0.0", "controller.gekf.r"),
        ("n_substeps = 10", "n_substeps = 0", "controller.gekf.n_substeps"),
        ("duration_s = 200.0", "duration_s = -5.0", "duration_s"),
        ("dt_s = 0.001\nsample", "dt_s = 0.0015\nsample", "controller.dt_s"),
        ("kx = 1.0", "kx = -1.0", "world.field.kx"),
        ("\nperiod_s = 0.01", "\nperiod_s = 0.0", "world.sensor.period_s"),
        ("[world]\ndt_s = 0.001", "[world]\ndt_s = 0.003", "controller.dt_s"),
        (
            "kind = \"holonomic\"\n\n[controller.esc]",
            "kind = \"diff-drive\"\n\n[controller.esc]",
            "controller.drive.kind",
        ),
        ("name = \"seed-sim\"", "name = \"seed-sim\"\nmotor = \"opencr\"", "motor"),
    ];
    for (from, to, key) in cases {
        let t = text();
        assert!(t.contains(from), "fixture lacks {from}");
        let e = Preset::parse("t", &t.replacen(from, to, 1)).unwrap_err().to_string();
        assert!(e.contains(key), "{to}: error should name {key}: {e}");
    }
}

#[test]
fn unknown_keys_are_refused() {
    let t = text().replace("c = 0.3", "c = 0.3\ncc = 1.0");
    match Preset::parse("t", &t) {
        Err(PresetError::Parse { source, .. }) => assert!(source.to_string().contains("cc"), "{source}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn a_tb3_preset_may_tighten_the_limits_but_not_widen_them() {
    let t = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../presets/tb3.toml")).unwrap();
    let with = |limits: &str| {
        t.replace(
            "ticks_per_rev = 4096\n\n[controller.esc]",
            &format!("ticks_per_rev = 4096\nlimits = {limits}\n\n[controller.esc]"),
        )
    };
    let tight = with("{ max_linear_mps = 0.1, max_angular_radps = 1.0, max_wheel_radps = 3.0 }");
    assert_ne!(tight, t, "fixture changed");
    Preset::parse("t", &tight).unwrap();
    // The old presets' 6.355 rad/s is above the exact XL430 limit 265 x 0.229 rpm = 6.35492 rad/s.
    let wide = with("{ max_linear_mps = 0.22, max_angular_radps = 2.84, max_wheel_radps = 6.355 }");
    let e = Preset::parse("t", &wide).unwrap_err().to_string();
    assert!(e.contains("controller.drive.limits.max_wheel_radps"), "{e}");
}
