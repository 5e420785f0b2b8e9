//! Firmware in the loop: the shipped sketches run on the emulated Uno
//! (`tb3-sim --sensor firmware-*`, firmware/sim/avr-board.c on libsimavr) in place of the
//! fake sensor; the real sensor-driver reads the board's bytes and the rest of the stack is
//! the same. The robot finds the lamp with each sketch, the driver rejects nothing in a
//! clean run, and the board faults (sensor not answering, reset, unplug) show in its
//! counters.
//!
//! Needs gcc-avr, avr-libc, arduino-core-avr and libsimavr-dev (scripts/setup.sh). Without
//! them the tests say so and pass, except under CI (`CI` set), which installs them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use lightseek_lab_stack::stack::{MotorKind, Proc, Stack, StackConfig};
use lightseek_lab_stack::truth::{self, is_stopped};
use lightseek_testkit::Deadline;
use lightseek_tests::{logs, remove_run_dir, stack_config};

const RADIUS_M: f64 = 0.15;

/// Builds the sketches and the harness into `target/firmware` (where tb3-sim looks); false
/// (after saying so) when the toolchain is missing outside CI.
fn firmware_built() -> bool {
    let needed = [
        "/usr/bin/avr-gcc",
        "/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h",
        "/usr/include/simavr/sim_avr.h",
    ];
    if !needed.iter().all(|p| Path::new(p).exists()) {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev (scripts/setup.sh)"
        );
        eprintln!("SKIPPED: gcc-avr / arduino-core-avr / libsimavr-dev not installed (scripts/setup.sh installs them)");
        return false;
    }
    let out = lightseek_testkit::process::bin_dir().parent().unwrap().join("firmware");
    std::fs::create_dir_all(&out).unwrap();
    let lock = std::fs::File::create(out.join(".build.lock")).unwrap();
    // flock(2): released when `lock` closes.
    lock.lock().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/build-firmware.sh");
    let status = Command::new(script).arg("--out").arg(&out).stdout(Stdio::null()).status().unwrap();
    assert!(status.success(), "scripts/build-firmware.sh failed");
    true
}

/// A stack whose tb3-sim runs `sensor` (through the run directory's tb3-sim.toml).
fn config(name: &str, sensor: &str, faults: Option<&str>) -> StackConfig {
    let mut cfg = stack_config(name, "tb3", MotorKind::Opencr);
    cfg.faults = faults.map(str::to_owned);
    std::fs::create_dir_all(&cfg.run_dir).unwrap();
    std::fs::write(cfg.sim_config(), format!("sensor = \"{sensor}\"\n")).unwrap();
    cfg
}

/// Runs the stack for `secs`; the ground truth and the sensor-driver's last stats line.
fn mission(cfg: &StackConfig, secs: u64) -> (Vec<truth::TruthRow>, HashMap<String, u64>) {
    let mut stack = Stack::start(cfg.clone()).unwrap_or_else(|e| panic!("{e}\n{}", logs(cfg)));
    let end = Deadline::after(Duration::from_secs(secs));
    while !end.passed() {
        std::thread::sleep(Duration::from_millis(200));
        let exited = stack.exited();
        assert!(exited.is_empty(), "{exited:?} exited during the mission\n{}", logs(cfg));
    }
    for (p, s) in stack.stop() {
        assert_eq!(s.and_then(|s| s.code()), Some(0), "{} did not exit cleanly\n{}", p.binary(), logs(cfg));
    }
    let rows = truth::read(&cfg.truth_csv()).unwrap_or_else(|e| panic!("{e}\n{}", logs(cfg)));
    let log = std::fs::read_to_string(cfg.log(Proc::SensorDriver)).unwrap_or_default();
    let sim_log = std::fs::read_to_string(cfg.log(Proc::Sim)).unwrap_or_default();
    assert!(sim_log.contains("emulated sensor board running"), "tb3-sim did not run the board:\n{sim_log}");
    (rows, driver_stats(&log))
}

/// `key=value` counters of the sensor-driver's last `stats` log line.
fn driver_stats(log: &str) -> HashMap<String, u64> {
    let line = log.lines().rev().find(|l| l.contains("stats") && l.contains("rejected=")).unwrap_or_default();
    line.split_whitespace()
        .filter_map(|kv| kv.split_once('='))
        .filter_map(|(k, v)| v.parse().ok().map(|v| (k.to_owned(), v)))
        .collect()
}

fn found(rows: &[truth::TruthRow], what: &str, cfg: &StackConfig) {
    let j = truth::judge(rows, RADIUS_M);
    eprintln!("{what}: {j:?}");
    assert!(j.converge_time_s.is_some(), "{what}: never stayed within {RADIUS_M} m: {j:?}\n{}", logs(cfg));
    assert!(j.final_distance_m < RADIUS_M, "{what}: {j:?}");
}

fn clean_run(sensor: &str) {
    if !firmware_built() {
        return;
    }
    let cfg = config(sensor, sensor, None);
    // 35 s: the fake sensor's stack settles within 0.10 m by 17.4 s (the harness, three starts),
    // these sketches within 0.15 m at 15.8-16.0 s.
    let (rows, stats) = mission(&cfg, 35);
    eprintln!("{sensor}: sensor-driver {stats:?}");
    found(&rows, sensor, &cfg);
    // Every line the sketch sent was good and in sequence.
    assert!(stats.get("samples_published").is_some_and(|n| *n > 1300), "{stats:?}");
    for key in ["rejected", "bad_checksum", "device_errors", "gaps", "resets", "read_errors"] {
        assert_eq!(stats.get(key), Some(&0), "{sensor}: {key} in a clean run: {stats:?}\n{}", logs(&cfg));
    }
    remove_run_dir(&cfg);
}

#[test]
fn the_bh1750_sketch_in_the_loop_finds_the_lamp() {
    clean_run("firmware-bh1750");
}

#[test]
fn the_photodiode_sketch_in_the_loop_finds_the_lamp() {
    clean_run("firmware-photodiode");
}

#[test]
fn board_faults_happen_to_the_emulated_board_and_the_driver_counts_them() {
    if !firmware_built() {
        return;
    }
    // The BH1750 stops answering for 1 s, the reset button, the USB cable out for 1.5 s.
    let cfg = config("firmware-faults", "firmware-bh1750", Some("6:drop:1,10:reset:0,14:disconnect:1.5"));
    let (rows, stats) = mission(&cfg, 21);
    eprintln!("faults: sensor-driver {stats:?}");
    let get = |k: &str| stats.get(k).copied().unwrap_or(0);
    // Each slot of the silent second is a LUXERR line (the sketch retries the sensor every
    // slot): 62 on an idle machine. The board's clock is the AVR's, paced to the wall clock
    // when it gets the CPU: a starved board (two cores shared with builds and a soak) ran as
    // few as 8 slots in that second; one that catches up after a stall fits a few more.
    assert!((3..=90).contains(&get("device_errors")), "{stats:?}");
    // The reset's banner mid-stream (the replugged board's banner goes out before the
    // driver has reopened the port, which restarts its sequence tracking anyway).
    assert!(get("resets") >= 1, "{stats:?}");
    assert!(get("reconnects") >= 1 && get("read_errors") >= 1, "{stats:?}");
    // At most the line each fault cut short; never a bad checksum.
    assert!(get("rejected") <= 3, "{stats:?}");
    assert_eq!(get("bad_checksum"), 0, "{stats:?}");
    // No samples while the sensor does not answer: the daemon's stale-input stop holds the
    // wheels at zero from 400 ms into the silent second (world time, as the fault schedule).
    let silent: Vec<_> = rows.iter().filter(|r| (6.4..7.0).contains(&r.t)).collect();
    let moving = silent.iter().filter(|r| !is_stopped(r)).count();
    eprintln!("sensor not answering: {moving} of {} truth rows moving 0.4-1.0 s into it", silent.len());
    assert!(silent.len() >= 50 && moving == 0, "the robot did not stop: {moving} rows moving\n{}", logs(&cfg));
    remove_run_dir(&cfg);
}
