//! The control tick without I/O: stale input, resume, NaN, limits, repeated samples.
//! (Moved from `daemon/tests/control.rs` with the tick; every assertion kept.)
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_control::{Control, ControllerConfig, LightReading, WheelReading, presets};
use lightseek_msg::CommandFlags;
use lightseek_tb3::DriveLimits;

const PERIOD_NS: u64 = 10_000_000;
const SAMPLE_NS: u64 = 20_000_000;

/// The tb3 preset's controller at the daemon's 100 Hz, with the timeouts the daemon's tests
/// always used: 3 sample periods (60 ms) and a 1 s frozen-value check.
fn config() -> ControllerConfig {
    let mut cfg = presets::load_controller("tb3").unwrap();
    cfg.dt_s = PERIOD_NS as f64 * 1e-9;
    cfg.sample_timeout_s = Some(3.0 * SAMPLE_NS as f64 * 1e-9);
    cfg.frozen_timeout_s = 1.0;
    cfg
}

fn control() -> Control {
    let valid = config().validate().unwrap();
    assert_eq!(valid.sample_timeout_ns(), 3 * SAMPLE_NS);
    assert_eq!(valid.frozen_timeout_ns(), 1_000_000_000);
    Control::new(&valid, 0)
}

fn sample(seq: u64, t_ns: u64, value_raw: f64) -> LightReading {
    LightReading { seq, t_read_ns: t_ns, value_raw, first_after_reset: false }
}

/// Light that varies along the robot's path, so the controller has something to climb.
fn lux(t_ns: u64) -> f64 {
    100.0 + 20.0 * (t_ns as f64 * 1e-9 * 0.7).sin()
}

fn within_limits(c: &lightseek_msg::WheelCommand) -> bool {
    let l = DriveLimits::TB3_BURGER;
    [c.left_radps, c.right_radps, c.linear_mps, c.angular_radps].iter().all(|v| v.is_finite())
        && c.left_radps.abs() <= l.max_wheel_radps + 1e-9
        && c.right_radps.abs() <= l.max_wheel_radps + 1e-9
        && c.linear_mps.abs() <= l.max_linear_mps + 1e-9
        && c.angular_radps.abs() <= l.max_angular_radps + 1e-9
}

#[test]
fn no_sample_yet_means_zero_and_stale() {
    let mut c = control();
    let out = c.tick(PERIOD_NS, [], None, &[]);
    assert!(out.command.is_zero_speed());
    assert!(out.command.flags.contains(CommandFlags::STALE_INPUT));
}

#[test]
fn fresh_samples_drive_then_silence_stops_then_resume_drives() {
    let mut c = control();
    let mut seq = 0;
    let mut latest = None;
    let mut moved = false;
    // 2 s of samples every 20 ms, ticks every 10 ms.
    for k in 1..=200_u64 {
        let now = k * PERIOD_NS;
        if now.is_multiple_of(SAMPLE_NS) {
            seq += 1;
            latest = Some(sample(seq, now, lux(now)));
        }
        let out = c.tick(now, latest, None, &[]);
        assert!(within_limits(&out.command), "tick {k}: {:?}", out.command);
        if k > 2 {
            assert!(!out.command.flags.contains(CommandFlags::STALE_INPUT), "tick {k}");
        }
        moved |= !out.command.is_zero_speed();
    }
    assert!(moved, "fresh input must produce motion");
    // Samples stop (the same one is seen again): stale after 3 sample periods = 60 ms.
    let last_t = 200 * PERIOD_NS;
    let mut stale_at = None;
    for k in 201..=220_u64 {
        let now = k * PERIOD_NS;
        let out = c.tick(now, latest, None, &[]);
        if out.command.flags.contains(CommandFlags::STALE_INPUT) {
            assert!(out.command.is_zero_speed());
            stale_at.get_or_insert(now - last_t);
        }
    }
    let stale_after = stale_at.expect("must go stale");
    assert!(stale_after > 3 * SAMPLE_NS && stale_after <= 3 * SAMPLE_NS + PERIOD_NS, "{stale_after} ns");
    // Samples return: the next tick with a fresh sample is not stale.
    let now = 221 * PERIOD_NS;
    let out = c.tick(now, [sample(seq + 1, now, lux(now))], None, &[]);
    assert!(!out.command.flags.contains(CommandFlags::STALE_INPUT));
    assert_eq!(out.stale_changed, Some(false));
    // Tick 1 (no sample yet) and ticks 207..=220 (more than 60 ms after the last sample).
    assert_eq!(c.counters().stale_ticks, 1 + 14);
}

#[test]
fn repeated_sample_is_not_a_new_measurement() {
    let mut c = control();
    let s = sample(1, PERIOD_NS, 100.0);
    c.tick(PERIOD_NS, [s], None, &[]);
    c.tick(2 * PERIOD_NS, [s], None, &[]);
    c.tick(3 * PERIOD_NS, [s], None, &[]);
    assert_eq!(c.counters().samples_received, 1);
    assert_eq!(c.esc().counters().measurements, 1);
}

#[test]
fn nan_sample_stops_and_resets_then_recovers() {
    let mut c = control();
    let mut seq = 0;
    for k in 1..=50_u64 {
        seq += 1;
        c.tick(k * PERIOD_NS, [sample(seq, k * PERIOD_NS, lux(k * PERIOD_NS))], None, &[]);
    }
    for bad in [f64::NAN, f64::INFINITY] {
        seq += 1;
        let now = (seq + 1) * PERIOD_NS;
        let out = c.tick(now, [sample(seq, now, bad)], None, &[]);
        assert!(out.command.is_zero_speed() && out.command.flags.contains(CommandFlags::FILTER_RESET));
        assert!(within_limits(&out.command));
    }
    let mut moved = false;
    for k in 0..100_u64 {
        seq += 1;
        let now = (seq + 1) * PERIOD_NS;
        let out = c.tick(now, [sample(seq, now, lux(now))], None, &[]);
        assert!(within_limits(&out.command));
        moved |= !out.command.is_zero_speed() && k > 0;
    }
    assert!(moved);
}

#[test]
fn heading_comes_from_wheel_odometry() {
    let mut c = control();
    let mut w = WheelReading { seq: 1, ..WheelReading::default() };
    c.tick(PERIOD_NS, [], Some(w), &[]);
    // A quarter turn in place: each wheel travels pi L / 4.
    let ticks = (std::f64::consts::PI * 0.160 / 4.0 / (std::f64::consts::TAU * 0.033) * 4096.0).round() as i32;
    w.seq = 2;
    w.left_ticks = -ticks;
    w.right_ticks = ticks;
    let out = c.tick(2 * PERIOD_NS, [], Some(w), &[]);
    assert!((out.telemetry.theta_rad - std::f64::consts::FRAC_PI_2).abs() < 0.01, "{}", out.telemetry.theta_rad);
}

#[test]
fn device_reset_flag_resets_the_filters() {
    let mut c = control();
    for k in 1..=20_u64 {
        c.tick(k * PERIOD_NS, [sample(k, k * PERIOD_NS, lux(k * PERIOD_NS))], None, &[]);
    }
    let mut s = sample(21, 21 * PERIOD_NS, 100.0);
    s.first_after_reset = true;
    let out = c.tick(21 * PERIOD_NS, [s], None, &[]);
    assert!(!out.command.flags.contains(CommandFlags::STALE_INPUT));
    // The GEKF re-anchored on the new sample instead of updating across the reset.
    assert_eq!(out.telemetry.grad_x, 0.0);
}

#[test]
fn a_frozen_value_stops_the_robot_and_a_changing_one_resumes() {
    let mut c = control();
    let mut seq = 0;
    let mut stale_at = None;
    // Samples keep coming every 20 ms, but the value never changes after t = 0.5 s.
    for k in 1..=300_u64 {
        let now = k * PERIOD_NS;
        let value = if now < 500_000_000 { lux(now) } else { 123.0 };
        if now.is_multiple_of(SAMPLE_NS) {
            seq += 1;
        }
        let out = c.tick(now, [sample(seq, now - now % SAMPLE_NS, value)], None, &[]);
        if out.command.flags.contains(CommandFlags::STALE_INPUT) && k > 5 {
            assert!(out.command.is_zero_speed());
            stale_at.get_or_insert(now);
        }
    }
    let t = stale_at.expect("a frozen value must stop the robot");
    assert!((1_500_000_000..=1_530_000_000).contains(&t), "stopped at {t} ns, expected 1 s after the freeze");
    let now = 301 * PERIOD_NS;
    let out = c.tick(now, [sample(seq + 1, now, 124.0)], None, &[]);
    assert!(!out.command.flags.contains(CommandFlags::STALE_INPUT));
}

#[test]
fn a_sensor_faster_than_the_loop_loses_no_sample() {
    // Three samples 3.3 ms apart per 10 ms tick: each reaches the estimator at its own time.
    let mut c = control();
    let mut seq = 0;
    for k in 1..=300_u64 {
        let now = k * PERIOD_NS;
        let batch: Vec<_> = (0..3)
            .map(|i| {
                seq += 1;
                let t = now - PERIOD_NS + (i + 1) * PERIOD_NS / 3;
                sample(seq, t, lux(t))
            })
            .collect();
        let out = c.tick(now, batch.iter().copied(), None, &[]);
        assert_eq!(out.command.t_sample_ns, batch[2].t_read_ns, "the newest sample stamps the command");
        // A repeat of what the last tick saw is not counted again.
        c.tick(now, batch[2..].iter().copied(), None, &[]);
    }
    assert_eq!(c.counters().samples_received, 900);
    assert_eq!(c.esc().counters().measurements, 900, "every sample went through the estimator");
}

/// Feeds `value(t)` every sample period from `from_ns` for `n` ticks; returns the first time
/// the tick stopped on stale input.
fn first_stale(c: &mut Control, seq: &mut u64, from_ns: u64, n: u64, value: impl Fn(u64) -> f64) -> Option<u64> {
    let mut stale_at = None;
    for k in 0..n {
        let now = from_ns + k * PERIOD_NS;
        if now.is_multiple_of(SAMPLE_NS) {
            *seq += 1;
        }
        let out = c.tick(now, [sample(*seq, now - now % SAMPLE_NS, value(now - now % SAMPLE_NS))], None, &[]);
        if out.command.flags.contains(CommandFlags::STALE_INPUT) && now > 100_000_000 {
            stale_at.get_or_insert(now);
        }
    }
    stale_at
}

#[test]
fn a_coarse_quantised_reading_may_repeat_for_seconds_but_a_frozen_one_still_stops() {
    // A BH1750's 4 lx step in dim light (60 lx, 15 steps): the reading flips between two
    // steps for 1 s, then repeats one for 4 s (the robot creeping through a weak gradient).
    let mut c = control();
    let mut seq = 0;
    let flip = |t: u64| if (t / SAMPLE_NS).is_multiple_of(2) { 60.0 } else { 64.0 };
    assert_eq!(first_stale(&mut c, &mut seq, PERIOD_NS, 100, flip), None);
    let start = 101 * PERIOD_NS;
    assert_eq!(first_stale(&mut c, &mut seq, start, 400, |_| 60.0), None, "a coarse repeat of 4 s stopped the robot");
    // Still the same value: frozen 5 s after its last change.
    let stopped = first_stale(&mut c, &mut seq, start + 400 * PERIOD_NS, 200, |_| 60.0).expect("never stopped");
    let since_change = stopped - (start - 2 * SAMPLE_NS);
    assert!((5_000_000_000..=5_060_000_000).contains(&since_change), "stopped {since_change} ns after the change");

    // The same step in bright light (400 lx, 100 steps) is fine: frozen after 1 s as always.
    let mut c = control();
    let mut seq = 0;
    let flip = |t: u64| if (t / SAMPLE_NS).is_multiple_of(2) { 400.0 } else { 404.0 };
    assert_eq!(first_stale(&mut c, &mut seq, PERIOD_NS, 100, flip), None);
    let stopped = first_stale(&mut c, &mut seq, start, 200, |_| 400.0).expect("never stopped");
    let since_change = stopped - (start - 2 * SAMPLE_NS);
    assert!((1_000_000_000..=1_060_000_000).contains(&since_change), "stopped {since_change} ns after the change");
}

#[test]
fn a_sensor_that_never_changed_stops_after_the_short_timeout_whatever_its_level() {
    // No step seen, nothing to call coarse: a reading frozen from its first sample at 8 lx.
    let mut c = control();
    let mut seq = 0;
    let stopped = first_stale(&mut c, &mut seq, PERIOD_NS, 200, |_| 8.0).expect("never stopped");
    assert!((1_000_000_000..=1_060_000_000).contains(&stopped), "stopped at {stopped} ns");
}
