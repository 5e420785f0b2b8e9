//! ROS 2 interop through a DDS that is neither Rust nor ours (issue 24, item 3): the real
//! binaries (tb3-sim, sensor-driver, lightseekd, motor-bridge) and ros2-bridge, and
//! `scripts/ros2-peer.py` on Python Cyclone DDS with the ROS 2 types under their wire names.
//! The peer reads /odom, /tf, /joint_states, /illuminance, /battery_state and /diagnostics,
//! drives the robot with /cmd_vel, sees the deadman stop it, has NaN, a flood and a second
//! publisher refused and counted, and starts and pauses the seek through the services.
//! Everything stays on 127.0.0.1 (the bridge's `ros.interfaces`, the peer's unicast
//! discovery), on a domain of its own.
//!
//! Needs python3 with cyclonedds (scripts/setup.sh); without it the test says so and passes
//! outside CI, and fails in CI.

use std::collections::HashMap;
use std::time::Duration;

use lightseek_lab_stack::stack::{MotorKind, Stack};
use lightseek_testkit::bus::unique_names;
use lightseek_testkit::process::{Output, Spawn};
use lightseek_tests::{logs, remove_run_dir, stack_config};

fn peer_available() -> bool {
    std::process::Command::new("python3").args(["-c", "import cyclonedds.domain"]).status().is_ok_and(|s| s.success())
}

fn script() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/ros2-peer.py")
}

#[test]
fn a_cyclone_dds_peer_reads_drives_pauses_and_resumes_the_robot() {
    if !peer_available() {
        assert!(std::env::var_os("CI").is_none(), "python3 with cyclonedds missing (scripts/setup.sh)");
        eprintln!("SKIP: python3 with cyclonedds missing (scripts/setup.sh installs it)");
        return;
    }
    let cfg = stack_config("ros2", "tb3", MotorKind::Opencr);
    let mut stack = Stack::start(cfg.clone()).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    // A domain of this run's own, so a parallel run or another DDS user does not cross it.
    let domain = 1 + std::process::id() % 200;
    let toml = cfg.run_dir.join("ros2.toml");
    std::fs::write(
        &toml,
        format!(
            "log_level = \"info\"\n[bus]\nprefix = \"{}\"\n[ros]\ndomain_id = {domain}\ninterfaces = [\"127.0.0.1\"]\n\
             service_mapping = \"cyclone\"\n[cmd_vel]\nenabled = true\n[services]\nenabled = true\n",
            cfg.prefix
        ),
    )
    .unwrap();
    let bridge_log = cfg.run_dir.join("ros2-bridge.log");
    let mut bridge = Spawn::bin("ros2-bridge")
        .arg("--config")
        .arg(&toml)
        .stdout(Output::File(bridge_log.clone()))
        .stderr(Output::File(cfg.run_dir.join("ros2-bridge.err")))
        .spawn();
    let peer = Spawn::path("python3")
        .arg(script())
        .args(["--domain", &domain.to_string(), "--loopback", "--listen-s", "3"])
        .run(Duration::from_secs(90));
    let bridge_text = || std::fs::read_to_string(&bridge_log).unwrap_or_default();
    // The transcript for the closing note.
    eprintln!(
        "--- peer transcript ---\n{}",
        peer.stdout.lines().filter(|l| !l.starts_with("CHECK")).collect::<Vec<_>>().join("\n")
    );
    assert_eq!(peer.code(), Some(0), "peer failed:\n{}\n{}\n{}", peer.stderr, bridge_text(), logs(&cfg));
    let status = bridge.stop(Duration::from_secs(5));
    assert_eq!(status.and_then(|s| s.code()), Some(0), "ros2-bridge did not stop cleanly:\n{}", bridge_text());
    for (p, s) in stack.stop() {
        assert_eq!(s.and_then(|s| s.code()), Some(0), "{} did not exit cleanly\n{}", p.binary(), logs(&cfg));
    }
    let c: HashMap<&str, &str> =
        peer.stdout.lines().filter_map(|l| l.strip_prefix("CHECK ")).filter_map(|l| l.split_once(' ')).collect();
    let num = |k: &str| -> f64 { c.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN) };
    let text = |k: &str| c.get(k).copied().unwrap_or("");
    let ctx = format!("{c:#?}\n{}", bridge_text());

    // Every topic arrives, at its rate, with turtlebot3_node's frames and fresh wall-clock stamps.
    for (topic, hz) in [("odom", 20.0), ("tf", 20.0), ("joint_states", 20.0), ("illuminance", 50.0)] {
        let r = num(&format!("topics.{topic}.rate_hz"));
        assert!((r - hz).abs() <= 0.2 * hz, "{topic} at {r} Hz, not {hz}\n{ctx}");
    }
    assert!(num("topics.diagnostics.rate_hz") >= 0.5, "{ctx}");
    assert_eq!(text("topics.odom.frames"), "odom,base_footprint", "{ctx}");
    assert_eq!(text("topics.tf.frames"), "odom,base_footprint", "{ctx}");
    assert_eq!(text("topics.joint_states.joints"), "wheel_left_joint,wheel_right_joint", "{ctx}");
    assert_eq!(text("topics.illuminance.frame"), "light_sensor_link", "{ctx}");
    for topic in ["odom", "tf", "illuminance"] {
        let age = num(&format!("topics.{topic}.stamp_age_ms"));
        assert!((0.0..500.0).contains(&age), "{topic} stamped {age} ms before it arrived\n{ctx}");
    }
    // 1 % of the reading: the variance is (0.01 lx)^2 per lx^2.
    let lux = num("topics.illuminance.lux");
    assert!((num("topics.illuminance.variance") - (0.01 * lux).powi(2)).abs() < 1e-3, "{ctx}");
    // The emulated OpenCR's pack: 12.00 V, full.
    assert!(num("topics.battery_state.rate_hz") >= 0.5, "{ctx}");
    assert!((num("topics.battery_state.voltage") - 12.0).abs() < 0.01, "{ctx}");
    assert_eq!(text("topics.battery_state.present"), "true", "{ctx}");

    // Teleop moves the robot (0.1 m/s for 2 s), the deadman stops it.
    assert_eq!(text("teleop.mode"), "manual", "{ctx}");
    assert!(num("teleop.first_cmd_to_moving_odom_ms") < 500.0, "{ctx}");
    assert!((0.12..0.25).contains(&num("teleop.distance_m")), "{ctx}");
    // Zero 0.5 s after the last command, seen on /odom (20 Hz) once the wheels stood.
    let deadman = num("deadman.last_cmd_to_standing_odom_ms");
    assert!((400.0..900.0).contains(&deadman), "deadman stop after {deadman} ms\n{ctx}");
    assert_eq!(text("deadman.mode_after"), "paused", "{ctx}");

    // Bad network input is refused and counted.
    assert!(num("bad_input.cmd_vel_refused_non_finite") >= 2.0, "{ctx}");
    assert!(num("bad_input.cmd_vel_refused_flood") >= 100.0, "{ctx}");
    assert!(num("bad_input.cmd_vel_refused_second_publisher") >= 1.0, "{ctx}");

    // The services: resume seeks (the robot moves), pause stops it.
    assert_eq!(text("resume.success"), "true", "{ctx}");
    assert_eq!(text("resume.robot_moved"), "true", "{ctx}");
    assert_eq!(text("pause.success"), "true", "{ctx}");
    assert_eq!(text("pause.mode"), "paused", "{ctx}");
    assert!(num("pause.standing_after_ms") < 1000.0, "{ctx}");
    remove_run_dir(&cfg);
}

#[test]
fn jazzy_teleops_twist_stamped_passes_the_gate() {
    if !peer_available() {
        assert!(std::env::var_os("CI").is_none(), "python3 with cyclonedds missing (scripts/setup.sh)");
        eprintln!("SKIP: python3 with cyclonedds missing (scripts/setup.sh installs it)");
        return;
    }
    // The bridge alone: what it accepts is counted on /diagnostics whether a daemon listens
    // on manual_cmd or not.
    let names = unique_names("ros2-stamped");
    let dir = std::env::temp_dir().join(names.prefix());
    std::fs::create_dir_all(&dir).unwrap();
    let domain = 1 + (std::process::id() + 100) % 200;
    let toml = dir.join("ros2.toml");
    std::fs::write(
        &toml,
        format!(
            "[bus]\nprefix = \"{}\"\n[ros]\ndomain_id = {domain}\ninterfaces = [\"127.0.0.1\"]\n\
             [cmd_vel]\nenabled = true\nstamped = true\n",
            names.prefix()
        ),
    )
    .unwrap();
    let mut bridge = Spawn::bin("ros2-bridge").arg("--config").arg(&toml).spawn();
    let peer = Spawn::path("python3")
        .arg(script())
        .args(["--domain", &domain.to_string(), "--loopback", "--stamped-only"])
        .run(Duration::from_secs(60));
    let status = bridge.stop(Duration::from_secs(5));
    eprintln!("{}", peer.stdout);
    assert_eq!(peer.code(), Some(0), "{}\n{}", peer.stderr, bridge.stderr_text());
    assert_eq!(status.and_then(|s| s.code()), Some(0), "{}", bridge.stderr_text());
    assert!(peer.stdout.contains("CHECK stamped.accepted 10"), "{}\n{}", peer.stdout, bridge.stderr_text());
    std::fs::remove_dir_all(&dir).ok();
}
