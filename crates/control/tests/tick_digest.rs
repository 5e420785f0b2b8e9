//! The tick's outputs, bit for bit, over a closed loop per built-in preset that passes through
//! every path of the tick: fresh input, repeats, several samples per tick, silence (stale),
//! a device reset, a NaN (filter fault), a frozen and a coarse sensor, repeated and unstamped
//! wheel states, saturation. Each run is folded into one digest of the outputs' `Debug` text
//! (shortest round-trip form, so equal text is equal bits for every finite f64), which a
//! refactor of the tick must leave unchanged.
//!
//! A deliberate change of the tick's behaviour or of a preset's `[controller]` changes the
//! digests: rerun with `TICK_DIGEST_PRINT=1 cargo test -p lightseek-control --test tick_digest
//! -- --nocapture` and replace them, saying why in the commit.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use std::fmt::Write as _;

use lightseek_control::{Control, ControllerConfig, DriveConfig, LightReading, WheelReading, presets};
use lightseek_core::MeasurementModel;
use lightseek_msg::{CommandFlags, LightFlags, LightSample, TelemetryFlags, WheelState};

/// t = 0 of the controller's clock, not 0, so the tick's time offsets are exercised.
const T0_NS: u64 = 1_000_000_000;
const RUN_S: f64 = 34.0;
const SOURCE: [f64; 2] = [0.7, 0.4];

fn fnv(mut h: u64, bytes: &[u8]) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The light at a point: a bright peak at [`SOURCE`].
fn field(p: [f64; 2]) -> f64 {
    let (dx, dy) = (p[0] - SOURCE[0], p[1] - SOURCE[1]);
    1000.0 / (1.0 + dx * dx + dy * dy)
}

/// What the sensor reads at `t_s`, by the run's segments.
fn reading(t_s: f64, p: [f64; 2], held: &mut Option<f64>) -> f64 {
    let v = field(p);
    if (24.0..25.6).contains(&t_s) || (28.0..29.6).contains(&t_s) {
        // Frozen: the same bits again and again.
        return *held.get_or_insert(v);
    }
    *held = None;
    if t_s >= 30.0 {
        // Dim and quantised: 4 lx steps of a twentieth of the light (coarse).
        return (v / 20.0 / 4.0).round() * 4.0;
    }
    v
}

fn run(name: &str, cfg: &ControllerConfig) -> u64 {
    let valid = cfg.validate().unwrap();
    let period_ns = (valid.dt_s() * 1e9).round() as u64;
    let sample_ns = (cfg.sample_period_s * 1e9).round() as u64;
    let mut c = Control::new(&valid, T0_NS);
    let mut text = String::new();
    let mut h = 0xcbf2_9ce4_8422_2325_u64;

    // The plant: a unicycle whose wheels follow the command exactly, or the point robot.
    let (geometry, ticks_per_rev) = match cfg.drive {
        DriveConfig::DiffDrive { geometry, ticks_per_rev, .. } => (Some(geometry), f64::from(ticks_per_rev)),
        DriveConfig::Holonomic {} => (None, 0.0),
    };
    let (mut x, mut y, mut th) = (0.0_f64, 0.0_f64, 0.3_f64);
    let (mut left_rad, mut right_rad) = (0.0_f64, 0.0_f64);
    let (mut cmd, mut planar) = ([0.0_f64; 2], [0.0_f64; 2]);
    let point = |x: f64, y: f64, th: f64| match geometry {
        Some(g) => [x + g.sensor_offset_m * th.cos(), y + g.sensor_offset_m * th.sin()],
        None => [x, y],
    };

    let mut seq = 0_u64;
    let mut next_sample_ns = T0_NS + 1_300_000;
    let mut held = None;
    let mut last: Option<LightSample> = None;
    let mut wheels = WheelState::zeroed();
    let mut batch: Vec<LightSample> = Vec::new();
    let mut flags_seen = [0_u64; 5];
    let ticks = (RUN_S * 1e9) as u64 / period_ns;
    for k in 1..=ticks {
        let now = T0_NS + k * period_ns;
        let dt_s = period_ns as f64 * 1e-9;
        // Advance the plant by the last command.
        match geometry {
            Some(g) => {
                left_rad += cmd[0] * dt_s;
                right_rad += cmd[1] * dt_s;
                let v = g.wheel_radius_m * (cmd[0] + cmd[1]) / 2.0;
                let w = g.wheel_radius_m * (cmd[1] - cmd[0]) / g.wheel_separation_m;
                x += v * th.cos() * dt_s;
                y += v * th.sin() * dt_s;
                th += w * dt_s;
            }
            None => {
                x += planar[0] * dt_s;
                y += planar[1] * dt_s;
            }
        }
        // The samples read since the last tick; the previous tick's newest comes again first.
        batch.clear();
        batch.extend(last);
        while next_sample_ns <= now {
            let t_s = (next_sample_ns - T0_NS) as f64 * 1e-9;
            let silent = (8.0..8.3).contains(&t_s);
            if !silent {
                seq += 1;
                let mut s = LightSample::zeroed();
                s.seq = seq;
                s.t_read_ns = next_sample_ns;
                s.value = if (10.0..10.0 + cfg.sample_period_s).contains(&t_s) {
                    f64::NAN
                } else {
                    reading(t_s, point(x, y, th), &mut held)
                };
                if last.is_some_and(|l| (l.t_read_ns - T0_NS) as f64 * 1e-9 < 8.3) && t_s >= 8.3 {
                    s.flags.insert(LightFlags::FIRST_AFTER_RESET);
                }
                batch.push(s);
                last = Some(s);
            }
            next_sample_ns += sample_ns;
        }
        // A new wheel state most ticks; every 7th repeats, every 5th is unstamped.
        if !k.is_multiple_of(7) {
            wheels.seq += 1;
            wheels.t_ns = if wheels.seq.is_multiple_of(5) { 0 } else { now - 3_000_000 };
            wheels.left_ticks = (left_rad / std::f64::consts::TAU * ticks_per_rev).round() as i64 as i32;
            wheels.right_ticks = (right_rad / std::f64::consts::TAU * ticks_per_rev).round() as i64 as i32;
        }
        // The bus's payloads, converted as the daemon converts them.
        let out = c.tick(now, batch.iter().map(LightReading::from), (k > 3).then(|| WheelReading::from(&wheels)), &[]);
        flags_seen[0] += u64::from(out.command.flags.contains(CommandFlags::SATURATED));
        flags_seen[1] += u64::from(out.telemetry.flags.contains(TelemetryFlags::SOURCE_FOUND));
        flags_seen[2] += u64::from(out.command.flags.contains(CommandFlags::FILTER_RESET));
        flags_seen[3] += u64::from(out.command.flags.contains(CommandFlags::STALE_INPUT));
        flags_seen[4] += u64::from(out.stale_changed.is_some());
        cmd = [out.command.left_radps, out.command.right_radps];
        planar = [out.planar.ux_mps, out.planar.uy_mps];
        text.clear();
        write!(text, "{out:?} {}", c.is_stale()).unwrap();
        h = fnv(h, text.as_bytes());
    }
    text.clear();
    write!(text, "{:?} {:?} {:?}", c.counters(), c.esc().counters(), c.odometry_pose()).unwrap();
    h = fnv(h, text.as_bytes());
    if std::env::var_os("TICK_DIGEST_PRINT").is_some() {
        println!("{name}: {h:#018x} ({text}) saturated, found, fault, stale, stale changes: {flags_seen:?}");
    }
    h
}

/// The robot's runs go through `sin`, `cos` and `atan2` (odometry, the offset point), whose last
/// bits are the target's libm's: x86_64's and aarch64's, each with Debian's glibc 2.36 (the
/// CI's two targets; Raspberry Pi OS bookworm has the same). The point-robot presets use none.
#[cfg(not(target_arch = "aarch64"))]
const TB3: [u64; 2] = [0x0c43e9b7ea20d72f, 0x57769e2af59cd414];
#[cfg(target_arch = "aarch64")]
const TB3: [u64; 2] = [0x635d7af02d48bcb2, 0xbf0db14d91abe1c7];

fn preset(name: &str) -> ControllerConfig {
    presets::load_controller(name).unwrap()
}

#[test]
fn every_preset_gives_the_recorded_digest() {
    let expected: &[(&str, u64)] = &[
        ("tb3", TB3[0]),
        ("tb3-moving", TB3[0]),
        ("seed-sim", 0x000ca21c8fa8788d),
        ("seed-light", 0xd9866b0da486d2eb),
        ("seed-moving", 0x000ca21c8fa8788d),
        ("seed-exp1", 0x3fd3b98a044d430c),
    ];
    let got: Vec<(&str, u64)> = expected.iter().map(|&(name, _)| (name, run(name, &preset(name)))).collect();
    assert_eq!(got, expected);
}

/// The point robot with the displacement model: its track is the integrated command.
#[test]
fn the_point_robot_with_a_displacement_track_gives_the_recorded_digest() {
    let mut cfg = preset("seed-sim");
    cfg.gekf.model = MeasurementModel::Displacement;
    assert_eq!(run("seed-sim displacement", &cfg), 0x64cfe5d056ea33ba);
}

/// The robot without the frozen check and with the consistent model (no track).
#[test]
fn the_robot_without_a_track_or_a_frozen_check_gives_the_recorded_digest() {
    let mut cfg = preset("tb3");
    cfg.gekf.model = MeasurementModel::Consistent;
    cfg.frozen_timeout_s = 0.0;
    assert_eq!(run("tb3 consistent", &cfg), TB3[1]);
}
