//! Process lifecycle of the real binary: SIGTERM exits 0 leaving a complete CSV and no
//! symlinks; a regular file at a port path is never replaced (exit 2).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod common;

use std::time::{Duration, Instant};

use lightseek_testkit::process::Spawn;

use common::{EXE, Sim, read_csv, serialize};

/// Longest a run to completion may take.
const RUN: Duration = Duration::from_secs(20);

#[test]
fn sigterm_exits_cleanly_with_a_full_csv_and_no_symlinks() {
    let mut sim = Sim::start("opencr", &[]);
    let started = Instant::now();
    std::thread::sleep(Duration::from_secs(2));
    let status = sim.stop();
    let ran_s = started.elapsed().as_secs_f64();
    assert_eq!(status.code(), Some(0), "{status:?}");
    assert!(!sim.light.exists() && std::fs::symlink_metadata(&sim.light).is_err(), "light symlink removed");
    assert!(std::fs::symlink_metadata(&sim.motor).is_err(), "motor symlink removed");
    let (header, rows) = read_csv(&sim.csv);
    assert_eq!(header, common::header());
    let last_t = rows.last().map_or(0.0, |r| r.t);
    assert!(last_t > 1.5 && last_t <= ran_s + 0.5, "last t {last_t} after {ran_s} s");
    assert!(rows.len() as f64 >= 100.0 * last_t * 0.99, "{} rows for {last_t} s", rows.len());
    // Rows are 10 ms apart in t and in mono_ns.
    for w in rows.windows(2) {
        assert!((w[1].t - w[0].t - 0.01).abs() < 1e-6, "{w:?}");
        assert_eq!(w[1].mono_ns - w[0].mono_ns, 10_000_000);
    }
}

#[test]
fn a_regular_file_at_the_port_path_is_refused() {
    let _guard = serialize();
    let dir = lightseek_testkit::temp_dir("tb3-sim");
    let light = dir.path().join("light");
    std::fs::write(&light, b"precious").expect("file");
    let out = Spawn::path(EXE)
        .arg("--light-port")
        .arg(&light)
        .arg("--motor-port")
        .arg(dir.path().join("motor"))
        .args(["--motor", "opencr", "--duration", "1"])
        .run(RUN);
    assert_eq!(out.code(), Some(2));
    let stderr = &out.stderr;
    assert!(stderr.contains(&light.display().to_string()), "{stderr}");
    assert_eq!(std::fs::read(&light).expect("still there"), b"precious");
    assert!(std::fs::symlink_metadata(dir.path().join("motor")).is_err(), "no motor symlink left");
}

#[test]
fn unknown_config_keys_and_bad_fault_specs_exit_2_naming_them() {
    let dir = lightseek_testkit::temp_dir("tb3-sim");
    let cfg = dir.path().join("sim.toml");
    std::fs::write(&cfg, "light_port = \"/tmp/x\"\nmotor_port = \"/tmp/y\"\nligth_rate = 3\n").expect("file");
    let out = Spawn::path(EXE).arg("--config").arg(&cfg).run(RUN);
    assert_eq!(out.code(), Some(2));
    assert!(out.stderr.contains("ligth_rate"));

    let out = Spawn::path(EXE)
        .args(["--light-port", "/tmp/a", "--motor-port", "/tmp/b", "--faults", "1:garbage:1,2:smoke:1"])
        .run(RUN);
    assert_eq!(out.code(), Some(2));
    let stderr = &out.stderr;
    assert!(stderr.contains("smoke") && stderr.contains("item 2"), "{stderr}");
}

#[test]
fn duration_ends_the_run_cleanly() {
    let _guard = serialize();
    let dir = lightseek_testkit::temp_dir("tb3-sim");
    let csv = dir.path().join("t.csv");
    let started = Instant::now();
    let out = Spawn::path(EXE)
        .arg("--light-port")
        .arg(dir.path().join("light"))
        .arg("--motor-port")
        .arg(dir.path().join("motor"))
        .args(["--motor", "xl430", "--duration", "1", "--prefix"])
        .arg(lightseek_testkit::bus::unique_names("tb3sim-dur").prefix())
        .arg("--truth-csv")
        .arg(&csv)
        .run(RUN);
    assert_eq!(out.code(), Some(0), "{}", out.stderr);
    assert!(started.elapsed() < Duration::from_secs(10));
    let (_, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 100, "1 s at 100 Hz");
    assert!((rows[99].t - 1.0).abs() < 1e-9);
    assert!(rows.iter().all(|r| r.motor_zeroed == 1), "XL430 torque is off at power-up");
    assert!(std::fs::symlink_metadata(dir.path().join("light")).is_err());
}
