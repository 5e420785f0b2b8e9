//! The real binary against a fake XL430 pair (ids 1 and 2) on a pty: setup sequence, Sync
//! Write of goal velocities (signs, 0.229 rpm units), command watchdog, bus-watchdog clear,
//! and the SIGTERM sequence.

mod common;

use std::time::Duration;

use common::{Bus, FakeDevice, Rx, STOP, args, spawn_bridge, wait_until};
use lightseek_bus::WheelStateFlags;
use lightseek_bus::payload::counters::motor_bridge as slot;
use lightseek_dxl::Instruction;
use lightseek_emu::{FakeXl430Pair, MotorFaults};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::OrPanic;
use lightseek_testkit::process::TestProcess;

const S: Duration = Duration::from_secs(1);

fn goals(records: &[Rx]) -> Vec<(u64, (i32, i32))> {
    records.iter().filter_map(|r| r.xl430_goals().map(|g| (r.t_ns, g))).collect()
}

fn started(device: &FakeDevice<FakeXl430Pair>, bus: &Bus) -> TestProcess {
    let bridge = spawn_bridge(device.dir(), &args(device, bus, "xl430"));
    let ready = wait_until(5 * S, || device.records().iter().any(|r| r.id == 2 && r.is_write(64, &[1])));
    assert!(ready, "no torque enable on wheel 2; log:\n{}", bridge.stderr_text());
    bridge
}

/// Index of the first record at or after `from` matching `pred`.
fn find(records: &[Rx], from: usize, pred: impl Fn(&Rx) -> bool) -> Option<usize> {
    records.iter().skip(from).position(pred).map(|i| i + from)
}

#[test]
fn setup_then_sync_write_goals_with_signs_and_units_then_watchdog_zero() {
    let device = FakeDevice::xl430_pair();
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);

    // Setup: ping both, then per wheel with torque off: velocity mode, drive mode, bus
    // watchdog cleared and armed at 10 x 20 ms, zero goal, torque on.
    let records = device.records();
    let ping1 = find(&records, 0, |r| r.id == 1 && r.instruction == Instruction::PING).or_panic("ping 1");
    let ping2 = find(&records, ping1, |r| r.id == 2 && r.instruction == Instruction::PING).or_panic("ping 2");
    for (id, drive_mode) in [(1u8, 0x04u8), (2, 0x05)] {
        let steps: [(u16, &[u8]); 7] =
            [(64, &[0]), (11, &[1]), (10, &[drive_mode]), (98, &[0]), (98, &[10]), (104, &[0, 0, 0, 0]), (64, &[1])];
        let mut at = ping2;
        for (address, data) in steps {
            at = find(&records, at, |r| r.id == id && r.is_write(address, data))
                .or_panic(&format!("wheel {id}: no write {data:?} at {address} in order; {records:?}"));
        }
    }
    let tables_ok = device.with_device(|p| {
        let t = p.wheels()[1].table();
        (t.get_u8(10), t.get_u8(11), t.get_u8(98), t.get_u8(64))
    });
    assert_eq!(tables_ok, (Some(0x05), Some(1), Some(10), Some(1)));

    // Left 2 rad/s, right -3 rad/s: 2 / (0.229 rpm) = 83.4 -> 83, -3 -> -125.1 -> -125.
    let seen = bus.pump(2.0, -3.0, 5 * S, || goals(&device.records()).iter().any(|(_, g)| *g == (83, -125)));
    assert!(seen, "goals never written; log:\n{}", bridge.stderr_text());
    // Forward on both: both positive (the right wheel's reversal is the servo's job).
    let mut last_sent_ns = 0;
    let seen = bus.pump(4.0, 4.0, 5 * S, || {
        last_sent_ns = monotonic_ns();
        goals(&device.records()).iter().any(|(_, g)| *g == (167, 167))
    });
    assert!(seen, "forward goals never written");
    // Every cycle also reads velocity + position of both wheels.
    let sync_reads = || {
        device
            .records()
            .iter()
            .filter(|r| r.instruction == Instruction::SYNC_READ && r.params == [128, 0, 8, 0, 1, 2])
            .count()
    };
    assert!(bus.pump(4.0, 4.0, 3 * S, || sync_reads() >= 5), "{} Sync Reads", sync_reads());
    last_sent_ns = monotonic_ns();

    // Commands stop: zero goals within the timeout plus margin.
    let zeroed = wait_until(3 * S, || goals(&device.records()).iter().any(|(t, g)| *t > last_sent_ns && *g == (0, 0)));
    assert!(zeroed, "never zeroed");
    let zero_ns =
        goals(&device.records()).iter().find(|(t, g)| *t > last_sent_ns && *g == (0, 0)).map_or(0, |(t, _)| *t);
    let latency_ms = (zero_ns - last_sent_ns) as f64 / 1e6;
    eprintln!("xl430 watchdog latency: {latency_ms:.1} ms");
    assert!((150.0..500.0).contains(&latency_ms), "{latency_ms} ms");
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn goals_never_exceed_the_velocity_limit() {
    let device = FakeDevice::xl430_pair();
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    for (l, r) in [(100.0, 100.0), (-1e9, 1e9), (f64::NAN, 1.0), (7.0, -6.0)] {
        let before = device.record_count();
        assert!(bus.pump(l, r, 3 * S, || device.record_count() >= before + 12));
    }
    let all = goals(&device.records());
    assert!(all.iter().any(|(_, g)| *g == (265, 265)), "full speed is the 265-unit limit");
    for (_, (l, r)) in &all {
        assert!(l.abs() <= 265 && r.abs() <= 265, "({l}, {r}) beyond the limit");
    }
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn a_tripped_bus_watchdog_is_cleared_and_rearmed() {
    let device = FakeDevice::xl430_pair();
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    let before = device.record_count();
    // A real trip (watchdog item -1, goal zeroed, goals refused until cleared).
    device.with_device(|p| p.wheels_mut()[1].trip_watchdog()).or_panic("trip");
    let cleared = wait_until(3 * S, || {
        let records = device.records();
        find(&records, before, |r| r.id == 2 && r.is_write(98, &[0]))
            .and_then(|i| find(&records, i, |r| r.id == 2 && r.is_write(98, &[10])))
            .is_some()
    });
    assert!(cleared, "tripped watchdog not cleared; log:\n{}", bridge.stderr_text());
    assert_eq!(device.with_device(|p| p.wheels()[1].table().get_u8(98)), Some(10));
    assert!(bridge.stderr_text().contains("bus watchdog had tripped"));
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn sigterm_zeroes_both_goals_then_turns_torque_off() {
    let device = FakeDevice::xl430_pair();
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    assert!(bus.pump(3.0, 3.0, 5 * S, || goals(&device.records()).iter().any(|(_, g)| *g == (125, 125))));
    bus.send(3.0, 3.0);
    bridge.terminate();
    let status = bridge.wait_timeout(5 * S).or_panic("no exit");
    assert_eq!(status.code(), Some(0), "log:\n{}", bridge.stderr_text());
    let records = device.records();
    let writes: Vec<&Rx> = records
        .iter()
        .filter(|r| r.instruction == Instruction::WRITE || r.instruction == Instruction::SYNC_WRITE)
        .collect();
    let n = writes.len();
    assert!(n >= 3);
    assert_eq!(writes[n - 3].xl430_goals(), Some((0, 0)), "{:?}", writes[n - 3]);
    assert!(writes[n - 2].id == 1 && writes[n - 2].is_write(64, &[0]), "{:?}", writes[n - 2]);
    assert!(writes[n - 1].id == 2 && writes[n - 1].is_write(64, &[0]), "{:?}", writes[n - 1]);
    for i in 0..2 {
        let t = device.with_device(|p| p.wheels()[i].table().clone());
        assert_eq!((t.get_i32(104), t.get_u8(64)), (Some(0), Some(0)));
    }
}

#[test]
fn silent_wheels_are_flagged_reopened_and_zeroed_first_on_every_reconnect() {
    let device = FakeDevice::xl430_pair();
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    assert!(bus.pump(2.0, 2.0, 5 * S, || goals(&device.records()).iter().any(|(_, g)| *g == (83, 83))));
    device.set_fault(MotorFaults::SILENT);
    // Sync Writes get no reply by protocol; the Sync Reads time out and the port is reopened.
    let closed = bus.pump(2.0, 2.0, 10 * S, || bridge.stderr_text().contains("closing"));
    assert!(closed, "never reopened; log:\n{}", bridge.stderr_text());
    let mark = device.record_count();
    let flagged = bus.drain_states().iter().any(|s| s.flags.contains(WheelStateFlags::DEVICE_ERROR));
    assert!(flagged, "DEVICE_ERROR not set while failing");
    device.set_fault(MotorFaults::NONE);
    let back = bus.health_where(10 * S, |h| h.counters[slot::RECONNECTS] >= 1).or_panic("no reconnect");
    assert!(back.counters[slot::TIMEOUTS] >= 1);
    let records = device.records();
    let pings: Vec<usize> =
        (mark..records.len()).filter(|&i| records[i].id == 1 && records[i].instruction == Instruction::PING).collect();
    assert!(!pings.is_empty(), "no reconnect attempt after the mark");
    for i in pings {
        assert_eq!(
            records[i - 1].xl430_goals(),
            Some((0, 0)),
            "reconnect attempt without a zero first: {:?}",
            records[i - 1]
        );
    }
    assert!(bus.pump(1.0, 1.0, 5 * S, || goals(&device.records()).iter().any(|(_, g)| *g == (42, 42))));
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}
