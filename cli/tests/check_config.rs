//! `lightseek check-config`: the shipped configs pass, and every kind of bad value is refused
//! with its key and rule before anything starts.

use std::time::Duration;

use lightseek_testkit::process::Spawn;
use lightseek_testkit::{OrPanic, temp_dir};

/// `lightseek check-config` on `text` saved as `name`: the exit code and stdout + stderr.
fn check(name: &str, text: &str) -> (Option<i32>, String) {
    let dir = temp_dir("lightseek-check");
    let path = dir.path().join(name);
    std::fs::write(&path, text).or_panic("write the config");
    let out = Spawn::bin("lightseek").arg("check-config").arg(&path).run(Duration::from_secs(60));
    (out.code(), out.all_output())
}

fn shipped(rel: &str) -> String {
    std::fs::read_to_string(format!("{}/../{rel}", env!("CARGO_MANIFEST_DIR"))).or_panic(rel)
}

#[test]
fn shipped_configs_and_presets_are_valid() {
    for (name, rel) in [
        ("lightseekd.toml", "deploy/config/lightseekd.toml"),
        ("sensor-driver.toml", "deploy/config/sensor-driver.toml"),
        ("motor-bridge.toml", "deploy/config/motor-bridge-opencr.toml"),
        ("motor-bridge-xl430.toml", "deploy/config/motor-bridge-xl430.toml"),
        ("tb3.toml", "presets/tb3.toml"),
        ("seed-sim.toml", "presets/seed-sim.toml"),
    ] {
        let (code, out) = check(name, &shipped(rel));
        assert_eq!(code, Some(0), "{rel}: {out}");
        assert!(out.starts_with("ok:"), "{out}");
    }
}

#[test]
fn every_bad_value_names_its_key() {
    let cases: &[(&str, &str, &str)] = &[
        ("lightseekd.toml", "rate_hz = 0.5", "rate_hz"),
        ("lightseekd.toml", "rate_hz = 2000.0", "rate_hz"),
        ("lightseekd.toml", "rate_hzz = 100.0", "rate_hzz"),
        ("lightseekd.toml", "preset = \"seed-sim\"", "TB3"),
        ("lightseekd.toml", "preset = \"nope\"", "nope"),
        ("lightseekd.toml", "sample_timeout_ms = -1.0", "sample_timeout_ms"),
        ("lightseekd.toml", "frozen_timeout_ms = -1.0", "frozen_timeout_ms"),
        ("lightseekd.toml", "[rt]\nfifo_priority = 0", "rt.fifo_priority"),
        ("lightseekd.toml", "[bus]\nprefix = \"a b\"", "bus.prefix"),
        // 2 Hz is too coarse for the tb3 preset's dither.
        ("lightseekd.toml", "rate_hz = 2.0", "dt_s"),
        ("sensor-driver.toml", "[serial]\nbaud = 0", "serial.baud"),
        ("sensor-driver.toml", "[serial]\nport = \"\"", "serial.port"),
        ("sensor-driver.toml", "[serial]\nreconnect_min_ms = 900\nreconnect_max_ms = 100", "reconnect"),
        ("sensor-driver.toml", "[parser]\nmax_value = -1.0", "parser.max_value"),
        ("motor-bridge.toml", "mode = \"servo\"", "mode"),
        ("motor-bridge.toml", "cmd_timeout_ms = 0", "cmd_timeout_ms"),
        ("motor-bridge.toml", "[limits]\nmax_linear_mps = 5.0", "limits.max_linear_mps"),
        ("preset.toml", "[controller]\ndt_s = 1.0", "controller"),
    ];
    for (name, text, key) in cases {
        let (code, out) = check(name, text);
        assert_eq!(code, Some(2), "{name} `{text}` accepted: {out}");
        assert!(out.contains(key), "{name} `{text}`: message must name `{key}`: {out}");
    }
}

#[test]
fn the_loop_period_is_said_and_a_conflict_names_both_keys() {
    let (code, out) = check("lightseekd.toml", "preset = \"tb3\"\nrate_hz = 200.0\n");
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("at 200 Hz (rate_hz; the controller's dt_s 0.01 s is replaced)"), "{out}");
    let (code, out) = check("lightseekd.toml", "preset = \"tb3\"\n");
    assert!(code == Some(0) && out.contains("preset `tb3` at 100 Hz\n"), "{out}");
    let inline = shipped("presets/tb3.toml");
    let inline = &inline[inline.find("[controller]").unwrap()..inline.find("[world]").unwrap()];
    let (code, out) = check("lightseekd.toml", &format!("rate_hz = 50.0\n{inline}"));
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("`rate_hz` = 50 and `controller.dt_s` = 0.01 both set the loop period"), "{out}");
}

#[test]
fn unknown_kind_is_an_error_that_says_what_to_do() {
    let (code, out) = check("something.toml", "x = 1");
    assert_eq!(code, Some(2));
    assert!(out.contains("--kind"), "{out}");
}

#[test]
fn a_preset_may_not_widen_the_robots_limits() {
    let dir = temp_dir("lightseek-check-wide");
    let preset = dir.path().join("wide.toml");
    // The limits are the controller's ([controller.drive], default the Burger's): widen one.
    let shipped = shipped("presets/tb3.toml");
    let drive = "[controller.drive]\nkind = \"diff-drive\"\n";
    let limits = "limits = { max_linear_mps = 1.5, max_angular_radps = 2.84, max_wheel_radps = 6.35 }\n";
    let text = shipped.replacen(drive, &format!("{drive}{limits}"), 1);
    assert_ne!(text, shipped, "presets/tb3.toml changed layout: widen its limits another way");
    std::fs::write(&preset, text).unwrap();
    let (code, out) = check("lightseekd.toml", &format!("preset = {:?}", preset.display().to_string()));
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("controller.drive.limits.max_linear_mps") && out.contains("0.22"), "{out}");
}
