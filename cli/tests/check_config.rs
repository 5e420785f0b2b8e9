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

/// Every `.toml` file in `rel` (a directory of the repository), sorted.
fn shipped_files(rel: &str) -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .or_panic(rel)
        .map(|e| e.or_panic(rel).path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_shipped_config_and_preset_is_valid() {
    // Found by listing the directories: a new file is checked without a change here, and
    // check-config must tell its kind from the file itself (no --kind).
    let mut checked = Vec::new();
    for dir in ["deploy/config", "presets", "presets/fleet"] {
        let files = shipped_files(dir);
        assert!(!files.is_empty(), "{dir}: no .toml files");
        for path in files {
            let out = Spawn::bin("lightseek").arg("check-config").arg(&path).run(Duration::from_secs(60));
            let text = out.all_output();
            assert_eq!(out.code(), Some(0), "{}: {text}", path.display());
            let what = text.strip_prefix(&format!("ok: {} is a valid ", path.display())).or_panic(&text);
            let name = path.file_name().or_panic("a file name").to_string_lossy().into_owned();
            checked.push((format!("{dir}/{name}"), what.lines().next().or_panic("a kind").to_owned()));
        }
    }
    let kind = |file: &str| checked.iter().find(|(f, _)| f == file).map(|(_, w)| w.as_str()).or_panic(file);
    assert_eq!(kind("deploy/config/lightseekd.toml"), "lightseekd config, preset `tb3` at 100 Hz");
    assert_eq!(kind("deploy/config/motor-bridge-opencr.toml"), "motor-bridge config, opencr mode on /dev/opencr");
    assert_eq!(kind("deploy/config/motor-bridge-xl430.toml"), "motor-bridge config, xl430 mode on /dev/u2d2");
    assert_eq!(kind("deploy/config/sensor-driver.toml"), "sensor-driver config, port /dev/lightsensor");
    assert_eq!(
        kind("deploy/config/record.toml"),
        "recorder config, recordings in /var/lib/lightseek/recordings, live view on 127.0.0.1:8765"
    );
    assert_eq!(
        kind("deploy/config/ros2.toml"),
        "ROS 2 bridge config, domain 0 (unless ROS_DOMAIN_ID), cmd_vel off, services off"
    );
    assert_eq!(
        kind("deploy/config/fleet-link.toml"),
        "fleet-link config, robot 1 starting at (0, 0) heading 0.0 deg, listen [\"tcp/0.0.0.0:7447\"], connect []"
    );
    assert!(kind("presets/tb3.toml").starts_with("preset's [controller] (diff-drive, dt 0.01 s"), "{checked:?}");
    assert!(kind("presets/seed-sim.toml").starts_with("preset's [controller] (holonomic, dt 0.001 s"), "{checked:?}");
    assert_eq!(
        kind("presets/fleet/line-3.toml"),
        "fleet file, 3 robots on preset `tb3` (the run is checked by lightseek-lab simulate)"
    );
    assert!(checked.len() >= 15, "7 deploy configs, 6 presets, 2 fleet files: {checked:?}");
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
        ("sensor-driver.toml", "[serial]\nbaud = \"fast\"", "`serial.baud`: TOML parse error at line 2"),
        ("sensor-driver.toml", "[rt]\nfifo_priority = 100", "rt.fifo_priority"),
        ("sensor-driver.toml", "log_level = \"loud\"", "log filter \"loud\" must be a level"),
        ("motor-bridge.toml", "[rt]\nfifo_priority = 0", "rt.fifo_priority"),
        ("motor-bridge.toml", "[limits]\nmax_linear_mps = \"fast\"", "`limits.max_linear_mps`"),
        ("lightseekd.toml", "log_level = \"loud\"", "log filter \"loud\" must be a level"),
        ("record.toml", "log_level = \"\"", "`log_level`"),
        ("ros2.toml", "[rt]\nfifo_priority = 0", "rt.fifo_priority"),
        ("record.toml", "max_file_mb = 0.5", "max_file_mb"),
        ("record.toml", "max_file_mb = 64.0\nmax_total_mb = 10.0", "max_total_mb"),
        ("record.toml", "[live]\nbind = \"\"", "live.bind"),
        ("record.toml", "[bus]\nprefix = \"a b\"", "bus.prefix"),
        ("record.toml", "max_files = 3", "max_files"),
        ("ros2.toml", "[ros]\ndomain_id = 300", "ros.domain_id"),
        ("ros2.toml", "[cmd_vel]\nmax_linear_mps = 1.0", "cmd_vel.max_linear_mps"),
        ("ros2.toml", "[publish]\nrate_hz = 0.0", "publish.rate_hz"),
        ("fleet-link.toml", "[robot]\nx_m = 1.0", "robot.id"),
        ("fleet-link.toml", "[robot]\nid = 2\n[link]\nrate_hz = 0.0", "link.rate_hz"),
        ("fleet-link.toml", "[robot]\nid = 2\n[zenoh]\nlisten = [\"udp/0.0.0.0:7447\"]", "zenoh.listen"),
        (
            "fleet-link.toml",
            "[robot]\nid = 2\n[zenoh]\nlisten = [\"tls/0.0.0.0:7447\"]",
            "zenoh.tls.root_ca_certificate",
        ),
        ("fleet-link.toml", "[robot]\nid = 2\n[zenoh]\nmode = \"client\"\nlisten = []", "zenoh.connect"),
        ("fleet-link.toml", "[robot]\nid = 2\nheading_deg = 400.0", "robot.heading_deg"),
        (
            "fleet.toml",
            "name = \"f\"\npreset = \"tb3\"\n[[robots]]\nid = 0\nx_m = 1.0\ny_m = 0.0\nheading_deg = 0.0",
            "robots[0].id",
        ),
        (
            "fleet.toml",
            "name = \"f\"\npreset = \"nope\"\n[[robots]]\nid = 1\nx_m = 1.0\ny_m = 0.0\nheading_deg = 0.0",
            "preset",
        ),
    ];
    for (name, text, key) in cases {
        let (code, out) = check(name, text);
        assert_eq!(code, Some(2), "{name} `{text}` accepted: {out}");
        assert!(out.contains(key), "{name} `{text}`: message must name `{key}`: {out}");
        assert!(out.contains(&format!("{name}: ")), "{name} `{text}`: message must name the file: {out}");
    }
}

#[test]
fn the_shared_keys_are_refused_as_each_process_file_is_read() {
    // log_level and bus.prefix are validating types in every process's config: a bad value
    // is a parse error naming the dotted key (before any validate()).
    for name in
        ["lightseekd.toml", "sensor-driver.toml", "motor-bridge.toml", "record.toml", "ros2.toml", "fleet-link.toml"]
    {
        for (text, key, rule) in [
            ("log_level = \"loud\"", "log_level", "must be a level"),
            ("[bus]\nprefix = \"a b\"", "bus.prefix", "service prefix \"a b\" has invalid character ' '"),
            ("[bus]\nprefix = \"\"", "bus.prefix", "service prefix is empty"),
        ] {
            let (code, out) = check(name, text);
            assert_eq!(code, Some(2), "{name} `{text}` accepted: {out}");
            assert!(out.contains(&format!("{name}: `{key}`: TOML parse error")), "{name} `{text}`: {out}");
            assert!(out.contains(rule), "{name} `{text}`: {out}");
        }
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
