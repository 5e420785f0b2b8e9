//! The preset loader: built-in names, paths, a file with only `[controller]`, other tables
//! ignored, and every shipped preset's controller valid.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_control::{DriveConfig, PresetError, presets};

const CONTROLLER: &str = r#"
[controller]
dt_s = 0.001
sample_period_s = 0.01

[controller.drive]
kind = "holonomic"

[controller.esc]
design = "gekf"
omega_radps = 30.0
c = 0.3
a0 = [1.0, 1.0]
lambda_per_s = [0.015, 0.0995]
alpha = [1.0, 1.0]
a_max = 10.0
grad_lpf_tau_s = 0.0
objective = { kind = "linear" }
hpf = { enabled = true, h_radps = [1.0, 1.0], init = "zero" }

[controller.gekf]
model = "consistent"
p0 = 4.0
q = 0.05
r = 0.5
n_substeps = 10
p_max = 1e6
max_interval_fraction = 0.25
"#;

/// A whole preset: a controller plus a world the loader must not look at.
const PRESET: &str = r#"
name = "inline"
description = "a point robot"
duration_s = 200.0
converge_radius_m = 0.1

[world]
dt_s = 0.001
[world.plant]
kind = "holonomic"
start = [2.0, 2.0]
[world.field]
kind = "quadratic"
whatever = "the world's own keys are its business"
"#;

#[test]
fn builtin_list_is_the_shipped_presets() {
    let names: Vec<_> = presets::builtin_names().collect();
    assert_eq!(names, ["seed-sim", "seed-exp1", "seed-light", "seed-moving", "tb3", "tb3-moving"]);
    for n in &names {
        assert!(presets::builtin(n).is_some_and(|t| t.contains("[controller")), "{n}");
    }
    assert!(presets::builtin("nope").is_none());
}

#[test]
fn every_builtin_controller_is_valid() {
    for name in presets::builtin_names() {
        let cfg = presets::load_controller(name).unwrap_or_else(|e| panic!("{name}: {e}"));
        cfg.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        // The seed's presets drive its point robot; the TB3 ones a TurtleBot3.
        assert_eq!(cfg.drive.is_holonomic(), name.starts_with("seed-"), "{name}: {:?}", cfg.drive);
    }
}

#[test]
fn a_preset_yields_only_its_controller() {
    let text = format!("{PRESET}\n{CONTROLLER}");
    let cfg = presets::parse_controller("inline", &text).unwrap();
    assert_eq!(cfg.drive, DriveConfig::Holonomic {});
    assert_eq!(cfg.esc.c, 0.3);
    cfg.validate().unwrap();
    // The same controller alone, in a file of its own.
    assert_eq!(presets::parse_controller("alone", CONTROLLER).unwrap(), cfg);
}

#[test]
fn a_file_without_controller_is_refused() {
    let e = presets::parse_controller("world-only", PRESET).unwrap_err();
    assert!(matches!(e, PresetError::Parse { .. }), "{e}");
    assert!(e.to_string().contains("controller") && e.to_string().contains("world-only"), "{e}");
}

#[test]
fn names_and_paths() {
    let e = presets::load_controller("no-such-preset").unwrap_err();
    assert!(matches!(e, PresetError::Unknown { .. }));
    assert!(e.to_string().contains("tb3-moving"), "lists the built-ins: {e}");

    let e = presets::load_controller("/nonexistent/dir/p.toml").unwrap_err();
    assert!(matches!(e, PresetError::Read { .. }), "{e}");

    let dir = std::env::temp_dir().join(format!("lightseek-control-presets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mine.toml");
    std::fs::write(&path, format!("{PRESET}\n{CONTROLLER}")).unwrap();
    let cfg = presets::load_controller(path.to_str().unwrap()).unwrap();
    assert!(cfg.drive.is_holonomic());
    // A file without the .toml extension is taken when it exists.
    let bare = dir.join("mine");
    std::fs::write(&bare, CONTROLLER).unwrap();
    assert_eq!(presets::load_controller(bare.to_str().unwrap()).unwrap(), cfg);
    std::fs::remove_dir_all(&dir).unwrap();
}
