//! The daemon's operating modes on the whole stack (docs/operating.md): booted paused it never
//! moves the wheels; start seeks and finds; pause zeroes within one tick and holds; resume
//! seeks again; manual drives through the limits, refuses or clamps bad input, and its deadman
//! zeroes within 0.5 s. Judged at the motor device (ground truth) and on the bus.

use lightseek_bus::{CommandFlags, ModeAction, ModeCause, ModeState, OperatingMode, RequestResult};
use lightseek_daemon::StartMode;
use lightseek_tb3::constants::{OPENCR_MAX_ANGULAR_RADPS, OPENCR_MAX_LINEAR_MPS};
use lightseek_tb3::{DriveLimits, MotorKind};

use crate::judge::{Run, Setup, distance, stopped, world_s};

/// The preset's `converge_radius_m`.
const RADIUS_M: f64 = 0.10;
/// One daemon tick at 100 Hz.
const TICK_S: f64 = 0.01;

fn paused(duration_s: f64) -> Setup {
    Setup { start_mode: StartMode::Paused, ..Setup::tb3(duration_s) }
}

/// The sensor's position in the truth row nearest `t_s`.
fn position_at(run: &Run, t_s: f64) -> (f64, f64) {
    let i = run.truth.partition_point(|r| r.t_s < t_s).min(run.truth.len() - 1);
    (run.truth[i].x_m, run.truth[i].y_m)
}

fn moved_m(run: &Run, from_s: f64, to_s: f64) -> f64 {
    let (a, b) = (position_at(run, from_s), position_at(run, to_s));
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// The first mode record published at or after world time `t_s`.
fn mode_after(run: &Run, t_s: f64) -> ModeState {
    *run.modes.iter().find(|m| world_s(m.t_ns) >= t_s).unwrap_or_else(|| panic!("no mode record after {t_s} s"))
}

/// Teleop at 10 Hz from now for `dur_s`: `cmd(k)` gives the k-th command.
fn teleop(run: &mut Run, dur_s: f64, cmd: impl Fn(u64) -> (f64, f64)) {
    let start = run.t_s();
    let mut k = 0;
    while run.t_s() < start + dur_s - 1e-9 {
        let (v, w) = cmd(k);
        run.manual(v, w);
        k += 1;
        run.until(start + k as f64 * 0.1);
    }
}

#[test]
fn booted_paused_the_wheels_never_move() {
    for seed in 1..=3 {
        let mut run = Run::start(&Setup { seed, stack_seed: 40 + seed, ..paused(20.0) });
        run.finish();
        assert!(run.truth.len() >= 1990, "{} rows", run.truth.len());
        for r in &run.truth {
            assert!(stopped(r) && r.wheel_l_radps == 0.0 && r.wheel_r_radps == 0.0, "seed {seed}: {r:?}");
        }
        assert_eq!(moved_m(&run, 0.0, 20.0), 0.0);
        assert!(run.commands.len() >= 1990);
        for c in &run.commands {
            assert!(c.is_zero_speed() && c.flags.contains(CommandFlags::STOPPED), "seed {seed}: {c:?}");
        }
        assert!(run.telemetry.is_empty(), "seed {seed}: the controller ran while paused");
        // 10 Hz records, every one paused since boot.
        assert!((195..=201).contains(&run.modes.len()), "{} mode records", run.modes.len());
        for m in &run.modes {
            assert_eq!((m.mode, m.cause), (OperatingMode::Paused.code(), ModeCause::Boot.code()));
        }
    }
}

#[test]
fn start_after_boot_seeks_and_finds_the_lamp() {
    for seed in 1..=2 {
        let mut run =
            Run::start(&Setup { seed, stack_seed: 50 + seed, heading_rad: 0.7 + seed as f64, ..paused(60.0) });
        run.until(3.0);
        assert!(run.truth.iter().all(stopped), "seed {seed}: moved before start");
        let id = run.request(ModeAction::Start);
        run.finish();
        let m = mode_after(&run, 3.0);
        assert_eq!((m.mode, m.request_id, m.request_result), (OperatingMode::Seeking.code(), id, 1));
        // The controller's first tick is the daemon's next, at t = one period.
        let first = run.telemetry[0];
        assert_eq!(first.tick, 1);
        assert!(world_s(first.t_tick_ns) - 3.0 <= TICK_S + 1e-9, "first tick {}", world_s(first.t_tick_ns));
        assert_eq!(first.t_tick_ns - first.t0_ns, 10_000_000);
        let (found_s, found_m) = run.first_found().unwrap_or_else(|| panic!("seed {seed}: never found"));
        eprintln!(
            "seed {seed}: started at 3 s, found at {found_s:.2} s {found_m:.3} m, end {:.3} m",
            distance(run.last())
        );
        // Within the bound crates/sim/tests/tb3.rs holds the preset to (50 s from the start).
        assert!(found_s < 3.0 + 50.0, "seed {seed}: found only at {found_s:.1} s");
        assert!(run.worst_found_distance_m() < RADIUS_M);
        assert!(distance(run.last()) < 0.05);
        assert!(run.modes.iter().any(|m| m.mode == OperatingMode::Found.code() && m.cause == 5), "found mode");
    }
}

#[test]
fn pause_zeroes_within_one_tick_holds_and_resume_seeks_again() {
    let mut run = Run::start(&Setup::tb3(70.0));
    run.until(6.0);
    assert!(!run.rows(5.0, 6.0).all(stopped), "seeking before the pause");
    let commands_before = run.commands.len();
    run.request(ModeAction::Pause);
    run.until(20.0);
    // The daemon's next tick commands zero: within one tick of the request.
    let first_after = run.commands[commands_before];
    let latency_s = world_s(first_after.t_tick_ns) - 6.0;
    assert!(first_after.is_zero_speed() && first_after.flags.contains(CommandFlags::STOPPED), "{first_after:?}");
    assert!(latency_s <= TICK_S + 1e-9, "zero {latency_s:.4} s after the pause");
    // The motor device follows within the bridge's cycle, and stays at zero.
    let device_s = run.stop_after_s(6.0, 20.0).unwrap();
    eprintln!("pause: daemon zero after {:.1} ms, device zero after {:.1} ms", latency_s * 1e3, device_s * 1e3);
    assert!(device_s <= 0.05, "device still moving {device_s:.3} s after the pause");
    assert!(run.commands[commands_before..].iter().all(|c| c.is_zero_speed()));
    assert!(moved_m(&run, 6.5, 20.0) < 1e-3, "moved {:.4} m while paused", moved_m(&run, 6.5, 20.0));
    let telemetry_at_pause = run.telemetry.len();
    assert_eq!(mode_after(&run, 6.0).mode, OperatingMode::Paused.code());
    // A second pause changes nothing; resume seeks with a fresh controller and finds the lamp.
    run.request(ModeAction::Pause);
    run.until(20.5);
    assert_eq!(run.modes.last().unwrap().request_result, RequestResult::Unchanged.code());
    run.request(ModeAction::Resume);
    run.finish();
    assert_eq!(run.telemetry[telemetry_at_pause].tick, 1, "resume restarts the controller");
    let resumed_s = run.resume_after_s(20.5).unwrap();
    assert!(resumed_s < 2.0, "moving again {resumed_s:.2} s after resume");
    let found = run
        .telemetry
        .iter()
        .skip(telemetry_at_pause)
        .find(|t| t.flags.contains(lightseek_bus::TelemetryFlags::SOURCE_FOUND))
        .map(|t| world_s(t.t_tick_ns));
    eprintln!(
        "resume at 20.5 s: moving after {resumed_s:.2} s, found at {found:?} s, end {:.3} m",
        distance(run.last())
    );
    assert!(found.is_some_and(|s| s < 20.5 + 40.0), "found after resume: {found:?}");
    assert!(distance(run.last()) < 0.05);
}

#[test]
fn manual_drives_within_the_limits_and_the_deadman_zeroes_within_half_a_second() {
    for motor in [MotorKind::Opencr, MotorKind::Xl430] {
        let mut run = Run::start(&Setup { motor, ..paused(12.0) });
        run.until(1.0);
        let start = position_at(&run, 1.0);
        // 3 s of 0.1 m/s and 0.5 rad/s at 10 Hz: an arc of 0.3 m.
        teleop(&mut run, 3.0, |_| (0.1, 0.5));
        let last_cmd_s = run.t_s() - 0.1;
        run.until(6.0);
        // The OpenCR takes the twist in 0.01 units; the XL430s' 0.229 rpm steps give 0.8 mm/s and
        // 0.01 rad/s.
        let (tol_v, tol_w) = match motor {
            MotorKind::Opencr => (1e-9, 1e-9),
            MotorKind::Xl430 => (0.002, 0.02),
        };
        for r in run.rows(1.5, 3.9) {
            assert!((r.cmd_v_mps - 0.1).abs() < tol_v && (r.cmd_w_radps - 0.5).abs() < tol_w, "{motor:?}: {r:?}");
        }
        let (x, y) = position_at(&run, 6.0);
        let travelled = (x - start.0).hypot(y - start.1);
        // Chord of a 0.2 m radius arc over 1.5 rad (the sensor point is 0.1 m ahead: a little more).
        eprintln!("{motor:?}: manual moved the sensor {travelled:.3} m");
        assert!((0.25..0.40).contains(&travelled), "{motor:?}: moved {travelled:.3} m");
        // The deadman: the daemon's first zero within 0.5 s of the last command, the device's
        // within one bridge cycle more, and it stays.
        let zero = run.commands.iter().find(|c| world_s(c.t_tick_ns) > last_cmd_s && c.is_zero_speed()).unwrap();
        let daemon_s = world_s(zero.t_tick_ns) - last_cmd_s;
        let device_s = run.stop_after_s(last_cmd_s, 6.0).unwrap();
        eprintln!(
            "{motor:?}: deadman zero {:.1} ms (daemon), {:.1} ms (device) after the last command",
            daemon_s * 1e3,
            device_s * 1e3
        );
        assert!(daemon_s <= 0.5 + 1e-9, "{motor:?}: daemon zero {daemon_s:.3} s after the last command");
        assert!(device_s <= 0.55, "{motor:?}: device zero {device_s:.3} s after the last command");
        assert!(moved_m(&run, last_cmd_s + 0.7, 6.0) < 1e-3);
        let m = *run.modes.last().unwrap();
        assert_eq!((m.mode, m.cause, m.deadman_stops), (OperatingMode::Paused.code(), ModeCause::Deadman.code(), 1));
        assert_eq!((m.manual_accepted, m.manual_refused, m.manual_clamped), (30, 0, 0));
        assert!(run.telemetry.is_empty(), "{motor:?}: the deadman pauses, never seeks");
    }
}

#[test]
fn bad_manual_commands_are_refused_or_clamped_counted_and_never_reach_a_motor() {
    let mut run = Run::start(&paused(8.0));
    run.until(1.0);
    // NaN, infinities and absurd speeds, interleaved, at 10 Hz for 3 s.
    teleop(&mut run, 3.0, |k| match k % 5 {
        0 => (f64::NAN, 0.0),
        1 => (0.0, f64::INFINITY),
        2 => (5.0, 0.0),
        3 => (-1e300, 40.0),
        _ => (0.1, f64::NEG_INFINITY),
    });
    run.finish();
    let limits = DriveLimits::default();
    for c in &run.commands {
        let values = [c.left_radps, c.right_radps, c.linear_mps, c.angular_radps];
        assert!(values.iter().all(|v| v.is_finite()), "{c:?}");
        assert!(
            c.linear_mps.abs() <= limits.max_linear_mps + 1e-12
                && c.angular_radps.abs() <= limits.max_angular_radps + 1e-12
        );
        assert!(
            c.left_radps.abs() <= limits.max_wheel_radps + 1e-9 && c.right_radps.abs() <= limits.max_wheel_radps + 1e-9
        );
    }
    for r in &run.truth {
        assert!(r.cmd_v_mps.is_finite() && r.cmd_w_radps.is_finite());
        assert!(
            r.cmd_v_mps.abs() <= OPENCR_MAX_LINEAR_MPS + 1e-9 && r.cmd_w_radps.abs() <= OPENCR_MAX_ANGULAR_RADPS + 1e-9
        );
    }
    // 5 m/s drove straight with both wheels at their limit, flagged; the non-finite ones were dropped.
    let at_limit = |v: f64| (v - limits.max_wheel_radps).abs() < 1e-9;
    assert!(
        run.commands
            .iter()
            .any(|c| c.flags.contains(CommandFlags::SATURATED) && at_limit(c.left_radps) && at_limit(c.right_radps))
    );
    let m = *run.modes.last().unwrap();
    assert_eq!((m.manual_refused, m.manual_accepted, m.manual_clamped), (18, 12, 12), "{m:?}");
    eprintln!("30 bad commands: {} refused, {} clamped", m.manual_refused, m.manual_clamped);
}

#[test]
fn manual_takes_over_from_seeking_and_the_deadman_pauses_it() {
    let mut run = Run::start(&Setup::tb3(12.0));
    run.until(5.0);
    let ticks = run.telemetry.len();
    teleop(&mut run, 1.0, |_| (-0.05, 0.0));
    run.finish();
    assert_eq!(run.telemetry.len(), ticks, "the controller stopped when manual took over");
    assert!(run.rows(5.1, 5.9).all(|r| (r.cmd_v_mps + 0.05).abs() < 1e-9 && r.cmd_w_radps == 0.0));
    let m = *run.modes.last().unwrap();
    assert_eq!((m.mode, m.cause), (OperatingMode::Paused.code(), ModeCause::Deadman.code()));
    assert!(run.rows(6.6, 12.0).all(stopped), "after the deadman the robot stays");
}

#[test]
fn a_pause_holds_against_a_teleop_that_keeps_publishing() {
    let mut run = Run::start(&paused(7.0));
    run.until(1.0);
    // Teleop at 0.1 m/s, 10 Hz: driving.
    teleop(&mut run, 1.0, |_| (0.1, 0.0));
    assert!(run.rows(1.5, 2.0).all(|r| (r.cmd_v_mps - 0.1).abs() < 1e-9), "driving before the pause");
    // A pause in the same tick as a command, and the teleop goes on for 2 s.
    let commands_before = run.commands.len();
    run.request(ModeAction::Pause);
    teleop(&mut run, 2.0, |_| (0.1, 0.0));
    let last_cmd_s = run.t_s() - 0.1;
    run.until(4.45);
    let m = mode_after(&run, 2.0);
    assert_eq!((m.mode, m.request_result), (OperatingMode::Paused.code(), RequestResult::Accepted.code()));
    let after = &run.commands[commands_before..];
    assert!(after.iter().all(|c| c.is_zero_speed() && c.flags.contains(CommandFlags::STOPPED)));
    let device_s = run.stop_after_s(2.0, 4.45).unwrap();
    let moved = moved_m(&run, 2.1, 4.45);
    eprintln!("pause under a 10 Hz teleop: device zero {:.1} ms after, {moved:.4} m moved", device_s * 1e3);
    assert!(device_s <= 0.05, "device zero {device_s:.3} s after the pause");
    assert!(moved < 1e-3, "moved {moved:.4} m while paused under the teleop");
    let m = *run.modes.last().unwrap();
    assert_eq!((m.mode, m.manual_refused, m.manual_accepted), (OperatingMode::Paused.code(), 20, 10), "{m:?}");
    // Silent for 0.5 s after the last refused command: the teleop takes over again.
    run.until(last_cmd_s + 0.51);
    teleop(&mut run, 0.3, |_| (0.1, 0.0));
    let m = *run.modes.last().unwrap();
    assert_eq!((m.mode, m.manual_accepted), (OperatingMode::Manual.code(), 13), "{m:?}");
    assert!((run.commands.last().unwrap().linear_mps - 0.1).abs() < 1e-9);
}

#[test]
fn a_second_sender_with_the_same_source_code_is_refused_while_the_first_holds() {
    let mut run = Run::start(&paused(4.0));
    run.until(1.0);
    let start_cmds = run.commands.len();
    // Two tools, both `test`, interleaved at 10 Hz each: +0.1 and -0.1 m/s.
    for k in 0..10 {
        run.manual(0.1, 0.0);
        run.until(1.0 + k as f64 * 0.1 + 0.05);
        run.manual_from(crate::judge::TELEOP + 1, -0.1, 0.0);
        run.until(1.0 + (k + 1) as f64 * 0.1);
    }
    run.until(2.2);
    let driven: Vec<f64> = run.commands[start_cmds..].iter().map(|c| c.linear_mps).filter(|v| *v != 0.0).collect();
    assert!(driven.len() >= 95 && driven.iter().all(|v| *v == 0.1), "the first holds: no sign flip");
    assert!(run.rows(1.1, 2.0).all(|r| (r.cmd_v_mps - 0.1).abs() < 1e-9), "the device: +0.1 throughout");
    let m = *run.modes.last().unwrap();
    assert_eq!((m.manual_accepted, m.manual_refused), (10, 10), "{m:?}");
}
