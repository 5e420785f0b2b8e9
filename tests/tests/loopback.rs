//! The real-time smoke mission: the real binaries over iceoryx2 and ptys against the simulated
//! TB3 find the lamp through the OpenCR, and every process stops cleanly. It proves the wiring
//! (binaries, bus, serial ports, clocks); the behaviour (both motor devices, a moving lamp,
//! several starts and seeds) is judged in virtual time by crates/harness/tests/stack.

use std::time::Duration;

use lightseek_lab_stack::stack::{MotorKind, Stack};
use lightseek_lab_stack::truth;
use lightseek_testkit::Deadline;
use lightseek_tests::{logs, remove_run_dir, stack_config};

const RADIUS_M: f64 = 0.15;

/// Runs the stack for `secs` and returns the ground truth.
fn mission(name: &str, preset: &str, motor: MotorKind, secs: u64) -> (Vec<truth::TruthRow>, String) {
    let cfg = stack_config(name, preset, motor);
    let mut stack = Stack::start(cfg.clone()).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    let end = Deadline::after(Duration::from_secs(secs));
    while !end.passed() {
        std::thread::sleep(Duration::from_millis(200));
        let exited = stack.exited();
        assert!(exited.is_empty(), "{exited:?} exited during the mission\n{}", logs(&cfg));
    }
    let statuses = stack.stop();
    for (p, s) in &statuses {
        assert_eq!(s.and_then(|s| s.code()), Some(0), "{} did not exit cleanly\n{}", p.binary(), logs(&cfg));
    }
    let rows = truth::read(&cfg.truth_csv()).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    let log_text = logs(&cfg);
    // Nothing left behind: the ptys' symlinks are gone with the world.
    assert!(!cfg.light_port().exists() && !cfg.motor_port().exists());
    remove_run_dir(&cfg);
    (rows, log_text)
}

fn assert_found(rows: &[truth::TruthRow], logs: &str, what: &str) {
    let j = truth::judge(rows, RADIUS_M);
    eprintln!("{what}: {j:?}");
    let span_s = rows.last().map_or(0.0, |r| r.t) - rows.first().map_or(0.0, |r| r.t);
    assert!(j.rows as f64 >= 100.0 * (span_s - 1.0), "too few truth rows ({span_s:.1} s): {j:?}");
    assert!(j.converge_time_s.is_some(), "{what}: never stayed within {RADIUS_M} m: {j:?}\n{logs}");
    assert!(j.final_distance_m < RADIUS_M, "{what}: {j:?}");
}

#[test]
fn finds_the_lamp_through_the_opencr() {
    // The harness settles within 0.10 m at 16.7-17.4 s (the real binaries here: within 0.15 m
    // at 16.1 s); 40 s leaves a loaded machine room.
    let (rows, logs) = mission("opencr", "tb3", MotorKind::Opencr, 40);
    assert_found(&rows, &logs, "opencr");
}
