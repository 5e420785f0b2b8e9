//! The fake OpenCR of the real binary, driven by a Dynamixel host built from lightseek-dxl:
//! identification, a forward command kept alive by the heartbeat, the firmware watchdog when
//! the heartbeat stops, and the firmware's command clamp. Then two independent clients:
//! `dynamixel2`, and the test kit's own encoder writing single command items.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod common;

use std::time::Duration;

use common::{DxlHost, Row, Sim, between, frame, read_csv};
use lightseek_dxl::instruction::{ping, read, write};
use lightseek_dxl::table::opencr;
use lightseek_dxl::units::opencr_velocity_command;
use lightseek_runtime::clock::monotonic_ns;

const MS: u64 = 1_000_000;

fn heartbeat(host: &mut DxlHost, beat: u8) {
    let r = host.transact(&frame(|b| write(b, opencr::ID, opencr::HEARTBEAT.address, &[beat])), 1);
    assert_eq!(r.len(), 1, "heartbeat answered");
    assert_eq!(r[0].error, 0);
}

fn command(host: &mut DxlHost, v_mps: f64, w_radps: f64) {
    let payload = opencr_velocity_command(v_mps, w_radps).expect("in range");
    let r = host.transact(&frame(|b| write(b, opencr::ID, opencr::CMD_VELOCITY_ADDRESS, &payload)), 1);
    assert_eq!(r.len(), 1, "command answered");
    assert_eq!(r[0].error, 0);
}

/// Heartbeats every 100 ms for `dur`, noting when each was answered; returns the time of the
/// last one.
fn beat_for(host: &mut DxlHost, beat: &mut u8, dur: Duration, beats: &mut Vec<u64>) -> u64 {
    let end = monotonic_ns() + dur.as_nanos() as u64;
    let mut last = monotonic_ns();
    while monotonic_ns() < end {
        *beat = beat.wrapping_add(1);
        heartbeat(host, *beat);
        last = monotonic_ns();
        beats.push(last);
        std::thread::sleep(Duration::from_millis(100));
    }
    last
}

/// Rows the firmware may legitimately have zeroed: a loaded machine can stall this test's
/// heartbeat thread past the firmware's 500 ms (less a margin for the sim's own clock), and
/// then zeroing is the behaviour under test, not a failure. Once zeroed, the command is gone
/// until written again, so the rest of the window is excused too.
fn excused_from(rows: &[Row], beats: &[u64]) -> Option<u64> {
    let stale_ns = 450 * MS;
    rows.iter().map(|r| r.mono_ns).find(|&t| {
        let last = beats.iter().rev().find(|&&b| b <= t).copied().unwrap_or(0);
        t.saturating_sub(last) >= stale_ns
    })
}

#[test]
fn heartbeat_keeps_the_command_and_its_loss_zeroes_the_wheels() {
    let mut sim = Sim::start("opencr", &[]);
    let mut host = DxlHost::open(&sim.motor);

    let r = host.transact(&frame(|b| ping(b, opencr::ID)), 1);
    assert_eq!(r.len(), 1, "ping answered");
    assert_eq!((r[0].id, r[0].error), (opencr::ID, 0));
    assert_eq!(u16::from_le_bytes([r[0].params[0], r[0].params[1]]), 0x5000);
    let r = host.transact(&frame(|b| read(b, opencr::ID, 0, 2)), 1);
    assert_eq!(r[0].params, [0x00, 0x50]);

    let r = host.transact(&frame(|b| write(b, opencr::ID, opencr::MOTOR_TORQUE_ENABLE.address, &[1])), 1);
    assert_eq!(r[0].error, 0);
    let mut beat = 0u8;
    let mut beats = Vec::new();
    beat = beat.wrapping_add(1);
    heartbeat(&mut host, beat);
    beats.push(monotonic_ns());
    let t_cmd = monotonic_ns();
    command(&mut host, 0.10, 0.0);
    let t_last_beat = beat_for(&mut host, &mut beat, Duration::from_secs(2), &mut beats);
    let t_stop = monotonic_ns();
    // Heartbeat stops here; wait well past the firmware's 500 ms.
    std::thread::sleep(Duration::from_millis(1500));

    // Over the firmware clamp: 0.30 m/s and 4 rad/s become ~0.2108 and ~2.635.
    beat = beat.wrapping_add(1);
    // Before the heartbeat that reconnects, less 300 ms: the truth rows carry the world's
    // step times, which lag real time while a loaded sim catches up.
    let t_reconnect = monotonic_ns() - 300 * MS;
    heartbeat(&mut host, beat);
    beats.push(monotonic_ns());
    let t_fast = monotonic_ns();
    command(&mut host, 0.30, 4.0);
    let t_fast_end = beat_for(&mut host, &mut beat, Duration::from_millis(600), &mut beats);
    let status = sim.stop();
    assert!(status.success(), "{status:?}");

    let (_, rows) = read_csv(&sim.csv);
    // Forward at 0.10 m/s after the 50 ms lag, never zeroed while the heartbeat was fresh.
    let moving = between(&rows, t_cmd + 300 * MS, t_stop);
    let stall = excused_from(&moving, &beats);
    let moving: Vec<Row> = moving.into_iter().filter(|r| stall.is_none_or(|t| r.mono_ns < t)).collect();
    if let Some(t) = stall {
        eprintln!("heartbeat thread stalled >= 450 ms at +{} ms: judging the rows before", (t - t_cmd) / MS);
    }
    for r in &moving {
        assert_eq!(r.motor_zeroed, 0, "zeroed with a fresh heartbeat: {r:?}");
        assert!((r.cmd_v - 0.10).abs() < 1e-9 && r.cmd_w == 0.0, "{r:?}");
    }
    if moving.len() > 100 {
        let (a, b) = (moving[0], moving[moving.len() - 1]);
        let dt = (b.mono_ns - a.mono_ns) as f64 * 1e-9;
        let speed = ((b.x - a.x).powi(2) + (b.y - a.y).powi(2)).sqrt() / dt;
        assert!((speed - 0.10).abs() < 0.015, "speed {speed} m/s");
        assert!(b.x > a.x, "moved forward along +x (heading 0)");
    } else {
        assert!(stall.is_some(), "{} rows in 1.7 s of motion", moving.len());
    }
    // Zeroed 500 ms after the last heartbeat: not before (less 100 ms for the host's stamp
    // after the reply), and within 500 ms more for the sim's tick on a loaded machine (the
    // exact 500 ms is the emulator's unit test).
    let after = between(&rows, t_last_beat, t_reconnect);
    let first_zero = after.iter().find(|r| r.motor_zeroed == 1).expect("watchdog zeroed the wheels");
    let delay_ms = (first_zero.mono_ns - t_last_beat) as f64 / 1e6;
    assert!((400.0..=1000.0).contains(&delay_ms), "zeroed {delay_ms} ms after the last heartbeat");
    let stalled = between(&rows, t_last_beat + 800 * MS, t_reconnect);
    assert!(!stalled.is_empty(), "no rows in the stall");
    for r in stalled {
        assert_eq!((r.motor_zeroed, r.cmd_v, r.cmd_w), (1, 0.0, 0.0), "{r:?}");
        assert!(r.wheel_l.abs() < 0.05 && r.wheel_r.abs() < 0.05, "{r:?}");
    }
    // Clamped like the firmware (up to a stall of the heartbeat, as above).
    let fast = between(&rows, t_fast + 100 * MS, t_fast_end);
    let stall = excused_from(&fast, &beats);
    assert!(!fast.is_empty());
    for r in fast.iter().filter(|r| stall.is_none_or(|t| r.mono_ns < t)) {
        assert!((r.cmd_v - 0.2108).abs() < 0.001, "{r:?}");
        assert!((r.cmd_w - 2.635).abs() < 0.005, "{r:?}");
    }
}

#[test]
fn dynamixel2_reads_the_model_number() {
    let sim = Sim::start("opencr", &[]);
    // 300 baud only stretches dynamixel2's reply timeout; a pty ignores the rate.
    let mut bus = dynamixel2::Bus::open(&sim.motor, 300).expect("dynamixel2 opens the pty");
    let ping = bus.ping(opencr::ID).expect("ping answered");
    assert_eq!((ping.motor_id, ping.data.model), (opencr::ID, 0x5000));
    let model = bus.read_u16(opencr::ID, opencr::MODEL_NUMBER.address).expect("read answered");
    assert_eq!(model.data, 0x5000);
    let millis_a = bus.read_u32(opencr::ID, opencr::MILLIS.address).expect("read answered").data;
    std::thread::sleep(Duration::from_millis(200));
    let millis_b = bus.read_u32(opencr::ID, opencr::MILLIS.address).expect("read answered").data;
    assert!((150..=1000).contains(&(millis_b - millis_a)), "millis {millis_a} -> {millis_b}");
}

/// The independent client (testkit's own encoder) on the real binary's pty: linear x alone,
/// then angular z alone (the linear goal kept), each moves the simulated robot as the
/// firmware would.
#[test]
fn single_item_writes_from_an_independent_client_move_the_robot() {
    use lightseek_testkit::dxl;
    let mut sim = Sim::start("opencr", &[]);
    let mut host = DxlHost::open(&sim.motor);
    let mut beat = 0u8;
    let mut beats: Vec<u64> = Vec::new();
    let send = |host: &mut DxlHost, address: u16, data: &[u8]| {
        let r = host.transact(&dxl::write(opencr::ID, address, data), 1);
        assert_eq!(r.len(), 1, "write {address} answered");
        assert_eq!(r[0].error, 0, "write {address}");
    };
    // Heartbeat 19, cmd_velocity_linear_x 150 and angular_z 170 (x100), per the firmware.
    let mut phase = |host: &mut DxlHost, address: u16, raw: i32| -> (u64, u64) {
        let t0 = monotonic_ns();
        for _ in 0..8 {
            beat = beat.wrapping_add(1);
            send(host, 19, &[beat]);
            beats.push(monotonic_ns());
            send(host, address, &raw.to_le_bytes());
            std::thread::sleep(Duration::from_millis(100));
        }
        (t0, monotonic_ns())
    };
    let (lin0, lin1) = phase(&mut host, 150, 10);
    let (ang0, ang1) = phase(&mut host, 170, 100);
    let status = sim.stop();
    assert!(status.success(), "{status:?}");

    let (_, rows) = read_csv(&sim.csv);
    // Rows a stall of this thread could have touched (a heartbeat gap >= 450 ms within the
    // 700 ms before: the firmware disconnects and wipes the goal until the next write, and
    // the truth rows' step times lag a loaded sim) are not judged.
    let gaps: Vec<(u64, u64)> = beats.windows(2).filter(|w| w[1] - w[0] >= 450 * MS).map(|w| (w[0], w[1])).collect();
    // A stall of the sim itself shows as zeroed rows (a late-handled heartbeat is a gap to
    // the board): the 700 ms after one are not judged either.
    let zeroed: Vec<u64> = rows.iter().filter(|r| r.motor_zeroed == 1).map(|r| r.mono_ns).collect();
    let fresh = |from: u64, to: u64| -> Vec<Row> {
        between(&rows, from + 300 * MS, to)
            .into_iter()
            .filter(|r| r.motor_zeroed == 0)
            .filter(|r| !gaps.iter().any(|&(g0, g1)| r.mono_ns + 700 * MS >= g0 && r.mono_ns <= g1 + 700 * MS))
            .filter(|r| !zeroed.iter().any(|&z| z <= r.mono_ns && r.mono_ns <= z + 700 * MS))
            .collect()
    };
    let linear = fresh(lin0, lin1);
    assert!(!linear.is_empty() || !gaps.is_empty(), "no heart-beating rows while driving straight");
    for r in &linear {
        assert!((r.cmd_v - 0.10).abs() < 1e-6 && r.cmd_w == 0.0, "linear x alone: {r:?}");
    }
    let turning = fresh(ang0, ang1);
    assert!(!turning.is_empty() || !gaps.is_empty(), "no heart-beating rows while turning");
    for r in &turning {
        assert!((r.cmd_v - 0.10).abs() < 1e-6 && (r.cmd_w - 1.0).abs() < 1e-6, "angular z alone, linear kept: {r:?}");
    }
}
