//! The fake XL430 pair on a simulated clock: mounting and drive mode, limits, EEPROM lock,
//! the bus watchdog, and Sync Write / Sync Read through the shared responder.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_dxl::device::Device;
use lightseek_dxl::instruction::{sync_read, sync_write};
use lightseek_dxl::packet::Packet;
use lightseek_dxl::table::xl430;
use lightseek_dxl::{DeviceError, Parser};
use lightseek_emu::xl430::{WATCHDOG_TRIPPED, WATCHDOG_UNIT_NS};
use lightseek_emu::{FakeXl430, FakeXl430Pair, MotorDevice, PresentWheels, Side};
use lightseek_tb3::RADPS_PER_VELOCITY_UNIT as U;

const MS: u64 = 1_000_000;
const T0: u64 = 1_000 * MS;

fn pair() -> FakeXl430Pair {
    FakeXl430Pair::new(T0).expect("boots")
}

fn wheels(p: &FakeXl430Pair) -> (f64, f64) {
    let w = p.wheel_command();
    (w.left_radps, w.right_radps)
}

/// Runs one encoded instruction through the pair; returns the status packets (id, err, params).
fn run(p: &mut FakeXl430Pair, now: u64, frame: &[u8]) -> Vec<(u8, u8, Vec<u8>)> {
    let mut parser: Parser<1024> = Parser::new();
    let mut replies = Vec::new();
    let mut out = [0u8; 1024];
    parser.push_slice(frame, |packet| {
        if let Packet::Instruction(i) = packet {
            let handled = p.handle(&i, now, &mut out).expect("fits");
            replies.extend_from_slice(&out[..handled.reply_len]);
        }
    });
    let mut statuses = Vec::new();
    let mut parser: Parser<1024> = Parser::new();
    parser.push_slice(&replies, |packet| {
        if let Packet::Status(s) = packet {
            statuses.push((s.id, s.error.byte(), s.params.to_vec()));
        }
    });
    statuses
}

fn encode(f: impl FnOnce(&mut [u8]) -> Result<usize, lightseek_dxl::EncodeError>) -> Vec<u8> {
    let mut buf = [0u8; 256];
    let n = f(&mut buf).expect("encodes");
    buf[..n].to_vec()
}

fn set_goals(p: &mut FakeXl430Pair, now: u64, l: i32, r: i32) {
    let (l, r) = (l.to_le_bytes(), r.to_le_bytes());
    let frame = encode(|b| sync_write(b, xl430::GOAL_VELOCITY.address, 4, [(1, &l[..]), (2, &r[..])]));
    assert!(run(p, now, &frame).is_empty(), "Sync Write is not answered");
}

fn torque_on(p: &mut FakeXl430Pair, now: u64) {
    let frame = encode(|b| sync_write(b, xl430::TORQUE_ENABLE.address, 1, [(1, &[1u8][..]), (2, &[1u8][..])]));
    run(p, now, &frame);
}

#[test]
fn the_right_wheel_is_mirrored_unless_its_drive_mode_reverses_it() {
    let mut p = pair();
    torque_on(&mut p, T0);
    set_goals(&mut p, T0, 100, 100);
    // Bit clear: the right wheel turns backward for a positive goal, as on a real TB3.
    assert_eq!(wheels(&p), (100.0 * U, -100.0 * U));
    let truth = p.truth();
    assert!(truth.command.linear_mps.abs() < 1e-12 && truth.command.angular_radps < 0.0);

    let mut p = pair();
    let frame =
        encode(|b| lightseek_dxl::instruction::write(b, 2, xl430::DRIVE_MODE.address, &[xl430::DRIVE_MODE_REVERSE]));
    assert_eq!(run(&mut p, T0, &frame), [(2, 0, vec![])]);
    torque_on(&mut p, T0);
    set_goals(&mut p, T0, 100, 100);
    assert_eq!(wheels(&p), (100.0 * U, 100.0 * U));
    assert!((p.truth().command.linear_mps - 0.033 * 100.0 * U).abs() < 1e-12);
    assert!(!p.truth().zeroed);
}

#[test]
fn present_values_follow_the_same_sense_as_the_goal() {
    let mut p = pair();
    // The plant's forward-positive encoders after 0.5 s at 2 rad/s on both wheels.
    let (pl, pr) = (652, 652);
    let present = PresentWheels { left_ticks: pl, right_ticks: pr, left_velocity_raw: 83, right_velocity_raw: 83 };
    p.update_present(present).expect("present");
    let frame = encode(|b| sync_read(b, xl430::PRESENT_POSITION.address, 4, &[1, 2]));
    let got: Vec<(u8, i32)> = run(&mut p, T0, &frame)
        .into_iter()
        .map(|(id, _, d)| (id, i32::from_le_bytes(d.try_into().expect("4 bytes"))))
        .collect();
    assert_eq!(got, [(1, pl), (2, -pr)], "right wheel mirrored with the bit clear");
    let velocity = p.wheels()[1].table().get_i32(xl430::PRESENT_VELOCITY.address);
    assert_eq!(velocity, Some(-83));
}

#[test]
fn goal_is_limited_and_torque_off_or_another_mode_holds_the_wheel() {
    let mut w = FakeXl430::new(1, Side::Left).expect("boots");
    assert_eq!(w.write(xl430::GOAL_VELOCITY.address, &1000i32.to_le_bytes()), Ok(()));
    assert_eq!(w.forward_raw(), 0, "torque off");
    assert_eq!(w.write(xl430::VELOCITY_LIMIT.address, &200i32.to_le_bytes()), Ok(()));
    assert_eq!(w.write(xl430::TORQUE_ENABLE.address, &[1]), Ok(()));
    assert_eq!(w.forward_raw(), 200, "clamped to the velocity limit");
    assert_eq!(
        w.write(xl430::VELOCITY_LIMIT.address, &265i32.to_le_bytes()),
        Err(DeviceError::Access),
        "EEPROM locked"
    );
    assert_eq!(w.write(xl430::TORQUE_ENABLE.address, &[0]), Ok(()));
    assert_eq!(w.write(xl430::OPERATING_MODE.address, &[3]), Ok(()));
    assert_eq!(w.write(xl430::TORQUE_ENABLE.address, &[1]), Ok(()));
    assert!(w.zeroed());
    assert_eq!(w.forward_raw(), 0, "position mode: no velocity control");
}

#[test]
fn bus_watchdog_trips_after_its_period_of_silence_and_clears_with_zero() {
    let mut p = pair();
    torque_on(&mut p, T0);
    let frame = encode(|b| sync_write(b, xl430::BUS_WATCHDOG.address, 1, [(1, &[5u8][..]), (2, &[5u8][..])]));
    run(&mut p, T0, &frame);
    set_goals(&mut p, T0, 50, -50);
    p.tick(T0 + 5 * WATCHDOG_UNIT_NS - MS).expect("tick");
    assert_eq!(p.trips(), 0);
    assert_ne!(wheels(&p), (0.0, 0.0));
    p.tick(T0 + 5 * WATCHDOG_UNIT_NS).expect("tick");
    assert_eq!(p.trips(), 2);
    assert_eq!(p.watchdog_events(), 2);
    assert!(p.truth().zeroed);
    assert_eq!(wheels(&p), (0.0, 0.0));
    for w in p.wheels() {
        assert!(w.tripped());
        assert_eq!(w.table().get_u8(xl430::BUS_WATCHDOG.address), Some(WATCHDOG_TRIPPED));
        assert_eq!(w.table().get_i32(xl430::GOAL_VELOCITY.address), Some(0));
    }
    // Goals are refused while tripped; re-arming without clearing too.
    let frame = encode(|b| lightseek_dxl::instruction::write(b, 1, xl430::GOAL_VELOCITY.address, &10i32.to_le_bytes()));
    assert_eq!(run(&mut p, T0 + 200 * MS, &frame)[0].1, DeviceError::DataRange.number());
    let frame = encode(|b| lightseek_dxl::instruction::write(b, 1, xl430::BUS_WATCHDOG.address, &[5]));
    assert_eq!(run(&mut p, T0 + 200 * MS, &frame)[0].1, DeviceError::DataRange.number());
    let frame = encode(|b| lightseek_dxl::instruction::write(b, 1, xl430::BUS_WATCHDOG.address, &[0]));
    assert_eq!(run(&mut p, T0 + 200 * MS, &frame), [(1, 0, vec![])]);
    assert!(!p.wheels()[0].tripped() && p.wheels()[1].tripped());
    // Watchdog 0 is off: no trip however long it is quiet.
    p.tick(T0 + 10_000 * MS).expect("tick");
    assert_eq!(p.trips(), 2);
    // Torque off does not trip either.
    let mut q = pair();
    let frame = encode(|b| sync_write(b, xl430::BUS_WATCHDOG.address, 1, [(1, &[1u8][..]), (2, &[1u8][..])]));
    run(&mut q, T0, &frame);
    q.tick(T0 + 1_000 * MS).expect("tick");
    assert_eq!(q.trips(), 0);
}

#[test]
fn a_forced_trip_is_a_real_trip() {
    let mut p = pair();
    torque_on(&mut p, T0);
    set_goals(&mut p, T0, 50, 50);
    p.wheels_mut()[1].trip_watchdog().expect("trip");
    let w = &p.wheels()[1];
    assert!(w.tripped() && w.zeroed());
    assert_eq!(w.table().get_u8(xl430::BUS_WATCHDOG.address), Some(WATCHDOG_TRIPPED));
    let frame = encode(|b| lightseek_dxl::instruction::write(b, 2, xl430::BUS_WATCHDOG.address, &[0]));
    assert_eq!(run(&mut p, T0, &frame), [(2, 0, vec![])]);
    assert!(!p.wheels()[1].tripped());
}
