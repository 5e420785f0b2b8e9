//! The fake XL430 pair of the real binary: Sync Write goals, Sync Read positions and
//! velocities, and the bus watchdog's trip and clear.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod common;

use std::time::Duration;

use common::{DxlHost, Sim, Status, between, frame, read_csv};
use lightseek_dxl::instruction::{read, sync_read, sync_write, write};
use lightseek_dxl::table::xl430;
use lightseek_runtime::clock::monotonic_ns;
use lightseek_tb3::RADPS_PER_VELOCITY_UNIT as DXL_VELOCITY_UNIT_RADPS;

const MS: u64 = 1_000_000;
const IDS: [u8; 2] = [xl430::LEFT_ID, xl430::RIGHT_ID];

fn i32s(replies: &[Status]) -> Vec<(u8, i32)> {
    replies.iter().map(|s| (s.id, i32::from_le_bytes(s.params.as_slice().try_into().expect("4 bytes")))).collect()
}

fn goals(host: &mut DxlHost, left: i32, right: i32) {
    let (l, r) = (left.to_le_bytes(), right.to_le_bytes());
    host.send(&frame(|b| sync_write(b, xl430::GOAL_VELOCITY.address, 4, [(1, &l[..]), (2, &r[..])])));
}

fn sync_read_i32(host: &mut DxlHost, address: u16) -> Vec<(u8, i32)> {
    let replies = host.transact(&frame(|b| sync_read(b, address, 4, &IDS)), 2);
    assert_eq!(replies.len(), 2, "both wheels answer the Sync Read");
    assert!(replies.iter().all(|s| s.error == 0), "{replies:?}");
    i32s(&replies)
}

fn write_ok(host: &mut DxlHost, id: u8, address: u16, data: &[u8]) {
    let r = host.transact(&frame(|b| write(b, id, address, data)), 1);
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].error, 0, "write {address} on {id}: {r:?}");
}

#[test]
fn sync_write_sync_read_and_the_bus_watchdog() {
    // The trip's timing is judged as deployed, under SCHED_FIFO where the OS permits (tb3-sim
    // inherits it): under the normal scheduler a loaded machine can hold the sim's read of
    // the arming write back past any bound.
    let fifo = lightseek_testkit::rt::fifo_as_deployed("the trip's timing");
    let mut sim = Sim::start("xl430", &[]);
    let mut host = DxlHost::open(&sim.motor);

    // With torque off the EEPROM takes the drive mode: reverse the right wheel so both
    // goals are forward-positive; then torque on (and the EEPROM is locked).
    write_ok(&mut host, 2, xl430::DRIVE_MODE.address, &[xl430::DRIVE_MODE_REVERSE]);
    for id in IDS {
        write_ok(&mut host, id, xl430::TORQUE_ENABLE.address, &[1]);
    }
    let locked = host.transact(&frame(|b| write(b, 1, xl430::DRIVE_MODE.address, &[0])), 1);
    assert_eq!(locked[0].error, 7, "EEPROM write with torque on is an access error");

    let p0 = sync_read_i32(&mut host, xl430::PRESENT_POSITION.address);
    let t_goal = monotonic_ns();
    goals(&mut host, 100, 100);
    let mut samples = Vec::new();
    while monotonic_ns() < t_goal + 1500 * MS {
        samples.push((monotonic_ns(), sync_read_i32(&mut host, xl430::PRESENT_POSITION.address)));
        std::thread::sleep(Duration::from_millis(50));
    }
    let v = sync_read_i32(&mut host, xl430::PRESENT_VELOCITY.address);
    assert_eq!(v.iter().map(|(id, _)| *id).collect::<Vec<_>>(), IDS);
    for (id, raw) in &v {
        assert!((raw - 100).abs() <= 2, "wheel {id} present velocity {raw}");
    }
    // 100 units = 22.9 rpm = 1563 ticks/s once the 50 ms lag has settled.
    let (ta, a) = samples.iter().find(|(t, _)| *t > t_goal + 300 * MS).cloned().expect("sample");
    let (tb, b) = samples.last().cloned().expect("sample");
    let dt = (tb - ta) as f64 * 1e-9;
    for i in 0..2 {
        assert!(a[i].1 > p0[i].1, "wheel {} moved forward", IDS[i]);
        let rate = f64::from(b[i].1 - a[i].1) / dt;
        assert!((rate - 1563.0).abs() < 0.15 * 1563.0, "wheel {} {rate} ticks/s", IDS[i]);
    }
    let t_drive_end = monotonic_ns();

    // Arm the watchdog at 10 x 20 ms, go quiet for 600 ms: both trip, report -1, stop.
    host.send(&frame(|b| sync_write(b, xl430::BUS_WATCHDOG.address, 1, [(1, &[10u8][..]), (2, &[10u8][..])])));
    let t_quiet = monotonic_ns();
    std::thread::sleep(Duration::from_millis(600));
    let t_tripped = monotonic_ns();
    for id in IDS {
        let r = host.transact(&frame(|b| read(b, id, xl430::BUS_WATCHDOG.address, 1)), 1);
        assert_eq!(r[0].params, [0xFF], "wheel {id} reports the trip");
    }
    let v = sync_read_i32(&mut host, xl430::PRESENT_VELOCITY.address);
    assert!(v.iter().all(|(_, raw)| *raw == 0), "stopped: {v:?}");
    let refused = host.transact(&frame(|b| write(b, 1, xl430::GOAL_VELOCITY.address, &50i32.to_le_bytes())), 1);
    assert_ne!(refused[0].error, 0, "goal refused while tripped");

    // Clear with 0, drive again.
    for id in IDS {
        write_ok(&mut host, id, xl430::BUS_WATCHDOG.address, &[0]);
        let r = host.transact(&frame(|b| read(b, id, xl430::BUS_WATCHDOG.address, 1)), 1);
        assert_eq!(r[0].params, [0]);
    }
    let t_clear = monotonic_ns();
    goals(&mut host, 100, 100);
    std::thread::sleep(Duration::from_millis(400));
    let v = sync_read_i32(&mut host, xl430::PRESENT_VELOCITY.address);
    assert!(v.iter().all(|(_, raw)| (raw - 100).abs() <= 2), "driving again: {v:?}");
    let status = sim.stop();
    assert!(status.success(), "{status:?}");

    let (_, rows) = read_csv(&sim.csv);
    let w = 100.0 * DXL_VELOCITY_UNIT_RADPS;
    for r in between(&rows, t_goal + 400 * MS, t_drive_end) {
        assert!((r.wheel_l - w).abs() < 0.05 && (r.wheel_r - w).abs() < 0.05, "{r:?}");
        assert!(r.theta.abs() < 0.01, "straight: {r:?}");
        assert_eq!(r.motor_zeroed, 0);
    }
    let quiet = between(&rows, t_quiet, t_tripped);
    assert!(quiet.iter().any(|r| r.motor_zeroed == 1), "the trip shows in the truth");
    if fifo {
        for r in between(&rows, t_quiet + 450 * MS, t_tripped) {
            assert_eq!((r.motor_zeroed, r.cmd_v), (1, 0.0), "{r:?}");
        }
    }
    assert!(between(&rows, t_clear + 300 * MS, u64::MAX).iter().all(|r| r.motor_zeroed == 0));
}
