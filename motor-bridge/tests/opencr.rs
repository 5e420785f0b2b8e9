//! The real binary against a fake OpenCR on a pty: setup, command encoding, heartbeat,
//! command watchdog, limits, device faults, unplug/replug, and the SIGTERM sequence.

mod common;

use std::time::Duration;

use common::{Bus, FakeDevice, Rx, STOP, args, spawn_bridge, wait_until};
use lightseek_bus::WheelStateFlags;
use lightseek_bus::payload::counters::motor_bridge as slot;
use lightseek_dxl::table::opencr;
use lightseek_emu::{FakeOpencr, MotorFaults};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::OrPanic;
use lightseek_testkit::process::TestProcess;

const S: Duration = Duration::from_secs(1);

/// Wheel speeds of the TB3 twist (v, w).
fn wheels(v_mps: f64, w_radps: f64) -> (f64, f64) {
    let half = 0.5 * w_radps * 0.160;
    ((v_mps - half) / 0.033, (v_mps + half) / 0.033)
}

fn velocity_writes(records: &[Rx]) -> Vec<(u64, (i32, i32))> {
    records.iter().filter_map(|r| r.opencr_velocity().map(|v| (r.t_ns, v))).collect()
}

fn started(device: &FakeDevice<FakeOpencr>, bus: &Bus) -> TestProcess {
    let bridge = spawn_bridge(device.dir(), &args(device, bus, "opencr"));
    let ready = wait_until(5 * S, || device.records().iter().any(|r| r.is_write(149, &[1])));
    assert!(ready, "no torque enable; log:\n{}", bridge.stderr_text());
    bridge
}

#[test]
fn connects_then_writes_commands_as_int32_x100_and_beats_the_heart() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);

    // Connection check first: Read 2 bytes at 0 from id 200, then (zero and) torque on.
    let records = device.records();
    let first = records.first().or_panic("nothing received");
    assert_eq!(
        (first.id, first.instruction, first.params.as_slice()),
        (200, lightseek_dxl::Instruction::READ, &[0, 0, 2, 0][..])
    );
    let torque_at = records.iter().position(|r| r.is_write(149, &[1])).or_panic("torque");
    assert!(records[..torque_at].iter().all(|r| r.opencr_velocity().is_none_or(|v| v == (0, 0))));

    // v = 0.1 m/s, w = 0.5 rad/s arrives as linear x = 10, angular z = 50.
    let (l, r) = wheels(0.1, 0.5);
    let seen = bus.pump(l, r, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (10, 50)));
    assert!(seen, "command never written; log:\n{}", bridge.stderr_text());
    let (l, r) = wheels(-0.05, -1.2);
    let seen = bus.pump(l, r, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (-5, -120)));
    assert!(seen, "negative command never written");

    // WheelState reports the applied command and when its bytes went out.
    let states = bus.drain_states();
    let applied = states.iter().rev().find(|s| s.cmd_seq_applied != 0).or_panic("no applied state");
    assert!(applied.t_cmd_written_ns > 0 && applied.t_cmd_written_ns <= applied.t_ns);
    assert!(!applied.flags.contains(WheelStateFlags::DEVICE_ERROR));

    // Heartbeat: +1 per write, about every 100 ms (0.1 s of tolerance on the mean).
    let t0 = monotonic_ns();
    assert!(wait_until(5 * S, || device
        .records()
        .iter()
        .filter(|r| r.t_ns > t0 && r.write().is_some_and(|w| w.0 == 19))
        .count()
        >= 11));
    let mut beats: Vec<(u64, u8)> = device
        .records()
        .iter()
        .filter_map(|r| r.write().filter(|w| w.0 == 19 && w.1.len() == 1).map(|w| (r.t_ns, w.1[0])))
        .collect();
    // A write whose reply timed out (a loaded machine delays the pty) is sent again with the
    // same value at the next cycle; the firmware only needs the value to change.
    beats.dedup_by_key(|b| b.1);
    for pair in beats.windows(2) {
        assert_eq!(pair[1].1, pair[0].1.wrapping_add(1), "heartbeat must increment by one: {beats:?}");
    }
    let n = beats.len() as u64;
    let mean_ms = (beats[beats.len() - 1].0 - beats[0].0) / (n - 1) / 1_000_000;
    eprintln!("heartbeat: {n} beats, mean interval {mean_ms} ms");
    assert!((80..=130).contains(&mean_ms), "heartbeat interval {mean_ms} ms");
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
    // The last state says the torque is off, and only the last one.
    let states = bus.drain_states();
    let last = states.last().or_panic("no WheelState");
    assert!(last.flags.contains(WheelStateFlags::TORQUE_OFF), "{last:?}");
    assert!(states[..states.len() - 1].iter().all(|s| !s.flags.contains(WheelStateFlags::TORQUE_OFF)));
}

#[test]
fn each_new_command_is_written_at_once_and_reported_with_its_first_write_time() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    // Commands every 15 ms: off the bridge's 20 ms fallback period, so a periodic bridge
    // would sit on each for 0-20 ms (10 ms on average).
    let mut sent = Vec::new();
    let mut states = Vec::new();
    for i in 0..40 {
        let (l, r) = wheels(0.001 * f64::from(i), 0.0);
        let t_ns = monotonic_ns();
        sent.push((bus.send(l, r), t_ns));
        std::thread::sleep(Duration::from_millis(15));
        states.extend(bus.drain_states());
    }
    std::thread::sleep(Duration::from_millis(100));
    states.extend(bus.drain_states());
    let mut delays_ms: Vec<f64> = sent
        .iter()
        .filter_map(|(seq, t_ns)| {
            let s = states.iter().find(|s| s.cmd_seq_applied == *seq)?;
            Some(s.t_cmd_written_ns.saturating_sub(*t_ns) as f64 / 1e6)
        })
        .collect();
    delays_ms.sort_by(f64::total_cmp);
    eprintln!("publish-to-write delays (ms): {delays_ms:?}");
    assert!(delays_ms.len() >= 30, "only {} of 40 commands reported as applied", delays_ms.len());
    // Judged against the 20 ms cycle, not a wake-up figure (that is the bench's): a bridge
    // that waits for its cycle has delays spread over 0-20 ms, median 10; one that writes at
    // once has the wake-up's, which a loaded two-core machine stretches past 3 ms at times.
    let median_ms = delays_ms[delays_ms.len() / 2];
    assert!(median_ms < 5.0, "median publish-to-write {median_ms} ms: the bridge waits for its cycle");
    // The last command is re-sent every period without new ones: its write time stays.
    let (last_seq, _) = sent[sent.len() - 1];
    let last: Vec<u64> = states.iter().filter(|s| s.cmd_seq_applied == last_seq).map(|s| s.t_cmd_written_ns).collect();
    assert!(last.len() >= 3, "{} states for the last command", last.len());
    assert!(last.iter().all(|t| *t == last[0]), "re-sends moved the first write time: {last:?}");
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn the_watchdog_zeroes_the_wheels_when_commands_stop() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    let (l, r) = wheels(0.1, 0.0);
    let mut last_sent_ns = 0;
    let moving = bus.pump(l, r, 5 * S, || {
        last_sent_ns = monotonic_ns();
        velocity_writes(&device.records()).iter().any(|(_, v)| *v == (10, 0))
    });
    assert!(moving, "never moving; log:\n{}", bridge.stderr_text());
    // The publisher stays alive but silent: only the timeout can zero the wheels.
    let zeroed =
        wait_until(3 * S, || velocity_writes(&device.records()).iter().any(|(t, v)| *t > last_sent_ns && *v == (0, 0)));
    assert!(zeroed, "never zeroed; log:\n{}", bridge.stderr_text());
    let zero_ns =
        velocity_writes(&device.records()).iter().find(|(t, v)| *t > last_sent_ns && *v == (0, 0)).map(|(t, _)| *t);
    let latency_ms = (zero_ns.unwrap_or(0) - last_sent_ns) as f64 / 1e6;
    eprintln!("watchdog latency: {latency_ms:.1} ms after the last command (timeout 200 ms)");
    assert!(latency_ms >= 150.0, "zeroed before the timeout: {latency_ms} ms");
    assert!(latency_ms < 500.0, "watchdog too slow: {latency_ms} ms");
    // Nonzero writes stop once zeroed.
    let after = velocity_writes(&device.records());
    assert!(after.iter().filter(|(t, _)| *t > zero_ns.unwrap_or(0)).all(|(_, v)| *v == (0, 0)));
    // Counted, and flagged on WheelState.
    let h = bus.health_where(3 * S, |h| h.counters[slot::WATCHDOG_ZEROINGS] >= 1).or_panic("watchdog not counted");
    assert!(h.counters[slot::COMMANDS_APPLIED] >= 1);
    let states = bus.drain_states();
    let last = states.last().or_panic("no WheelState");
    assert!(last.flags.contains(WheelStateFlags::WATCHDOG_ZEROED));
    assert_eq!(last.cmd_seq_applied, 0);
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn a_departing_publisher_zeroes_the_wheels_without_waiting_for_the_timeout() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let mut bus = Bus::new();
    // A long timeout, so only the departure can explain a quick zero.
    let mut a = args(&device, &bus, "opencr");
    a.extend(["--cmd-timeout-ms", "5000"].map(String::from));
    let mut bridge = spawn_bridge(device.dir(), &a);
    assert!(wait_until(5 * S, || device.records().iter().any(|r| r.is_write(149, &[1]))));
    let (l, r) = wheels(0.1, 0.0);
    assert!(bus.pump(l, r, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (10, 0))));
    let gone_ns = monotonic_ns();
    bus.drop_publisher();
    let zeroed =
        wait_until(3 * S, || velocity_writes(&device.records()).iter().any(|(t, v)| *t > gone_ns && *v == (0, 0)));
    assert!(zeroed, "not zeroed; log:\n{}", bridge.stderr_text());
    let zero_ns =
        velocity_writes(&device.records()).iter().find(|(t, v)| *t > gone_ns && *v == (0, 0)).map_or(0, |(t, _)| *t);
    let latency_ms = (zero_ns - gone_ns) as f64 / 1e6;
    eprintln!("publisher-gone latency: {latency_ms:.1} ms (timeout 5000 ms)");
    assert!(latency_ms < 1000.0, "{latency_ms} ms");
    assert!(bridge.stderr_text().contains("command publisher left"));
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn nan_and_huge_commands_never_reach_the_device() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    let bad = [
        (f64::NAN, 1.0),
        (1.0, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NAN),
        (1e9, 1e9),
        (-1e12, -1e12),
        (-1e6, 1e6),
        (f64::MAX, f64::MAX),
        (50.0, 49.0),
    ];
    for (l, r) in bad {
        let before = device.record_count();
        // Each for at least four bridge cycles' worth of device traffic.
        assert!(bus.pump(l, r, 3 * S, || device.record_count() >= before + 8), "bridge stalled");
    }
    // Full speed ahead is scaled to the wheel limit (6.355 rad/s = 0.2097 m/s -> 21).
    let (l, r) = (1e9, 1e9);
    assert!(bus.pump(l, r, 3 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (21, 0))));
    let writes = velocity_writes(&device.records());
    assert!(writes.len() > 20);
    for (_, (linear, angular)) in &writes {
        assert!(linear.abs() <= 22, "linear {linear} beyond 0.22 m/s");
        assert!(angular.abs() <= 284, "angular {angular} beyond 2.84 rad/s");
        // Wheel speeds stay within 6.355 rad/s (plus the x100 rounding).
        let v = f64::from(*linear) / 100.0;
        let w = f64::from(*angular) / 100.0;
        for wheel in [(v - w * 0.08) / 0.033, (v + w * 0.08) / 0.033] {
            assert!(wheel.abs() <= 6.355 + 0.005 / 0.033 + 0.08 * 0.005 / 0.033, "wheel {wheel} rad/s");
        }
    }
    // Spinning in place at 1e6 rad/s is held at the angular/wheel limit, direction kept (left back).
    assert!(writes.iter().any(|(_, (l, a))| *l == 0 && *a > 0));
    let h = bus.health_where(3 * S, |h| h.counters[slot::COMMANDS_REJECTED] >= 3).or_panic("rejections not counted");
    eprintln!("commands rejected: {}", h.counters[slot::COMMANDS_REJECTED]);
    assert!(bridge.is_running());
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn crc_errors_timeouts_wrong_ids_and_error_bytes_are_counted_and_service_resumes() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    let (l, r) = wheels(0.1, 0.0);
    assert!(bus.pump(l, r, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (10, 0))));
    for fault in [MotorFaults::BAD_CRC, MotorFaults::SILENT, MotorFaults::WRONG_ID, MotorFaults::STATUS_ERROR] {
        device.set_fault(fault);
        let faulted = |d: &FakeDevice<FakeOpencr>| d.records().iter().filter(|r| r.fault == fault).count();
        assert!(bus.pump(l, r, 5 * S, || faulted(&device) >= 6), "{fault:?}: bridge stopped talking");
        device.set_fault(MotorFaults::NONE);
        let before = device.record_count();
        assert!(bus.pump(l, r, 5 * S, || device.record_count() >= before + 9), "{fault:?}: no recovery");
        assert!(bridge.is_running(), "{fault:?}: bridge died; log:\n{}", bridge.stderr_text());
    }
    let h = bus
        .health_where(3 * S, |h| {
            h.counters[slot::CRC_ERRORS] >= 1 && h.counters[slot::TIMEOUTS] >= 1 && h.counters[slot::SERIAL_ERRORS] >= 2
        })
        .or_panic("faults not counted");
    eprintln!(
        "crc_errors {} timeouts {} serial_errors {} reconnects {}",
        h.counters[slot::CRC_ERRORS],
        h.counters[slot::TIMEOUTS],
        h.counters[slot::SERIAL_ERRORS],
        h.counters[slot::RECONNECTS]
    );
    // Normal service: a new command is written and WheelState is clean again.
    let (l2, r2) = wheels(0.15, 0.3);
    assert!(bus.pump(l2, r2, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (15, 30))));
    let mut clean = false;
    assert!(bus.pump(l2, r2, 3 * S, || {
        clean = bus.drain_states().last().is_some_and(|s| !s.flags.contains(WheelStateFlags::DEVICE_ERROR));
        clean
    }));
    let log = bridge.stderr_text();
    assert!(
        log.contains("CRC")
            && log.contains("no reply")
            && log.contains("where id 200 was expected")
            && log.contains("ResultFail"),
        "{log}"
    );
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn unplug_and_replug_reconnects_and_writes_zero_first() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    let (l, r) = wheels(0.1, 0.0);
    assert!(bus.pump(l, r, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (10, 0))));
    device.unplug();
    let down = bus.health_where(5 * S, |h| h.fault == lightseek_bus::payload::fault::DEVICE_DISCONNECTED);
    assert!(down.is_some(), "disconnect not reported; log:\n{}", bridge.stderr_text());
    // Reopening fails while unplugged (the path is gone); the bridge keeps trying.
    assert!(wait_until(5 * S, || bridge.stderr_text().contains("reconnect failed")), "log:\n{}", bridge.stderr_text());
    assert!(bridge.is_running());
    let before = device.record_count();
    device.replug();
    let back = bus.health_where(10 * S, |h| h.counters[slot::RECONNECTS] >= 1);
    assert!(back.is_some(), "no reconnect; log:\n{}", bridge.stderr_text());
    let records = device.records();
    let first = records.get(before).or_panic("nothing after replug");
    assert_eq!(first.opencr_velocity(), Some((0, 0)), "first write after reconnect must be zero: {first:?}");
    assert!(records[before..].iter().any(|r| r.is_write(149, &[1])), "torque re-enabled");
    assert!(bus.pump(l, r, 5 * S, || velocity_writes(&device.records()[before..]).iter().any(|(_, v)| *v == (10, 0))));
    assert_eq!(bridge.stop(STOP).map(|s| s.code()), Some(Some(0)));
}

#[test]
fn sigterm_writes_zero_then_torque_off_and_exits_0() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let mut bridge = started(&device, &bus);
    let (l, r) = wheels(0.1, 1.0);
    assert!(bus.pump(l, r, 5 * S, || velocity_writes(&device.records()).iter().any(|(_, v)| *v == (10, 100))));
    // Connect the Health subscriber now: samples of a publisher gone before the first receive are lost.
    assert!(bus.health_where(3 * S, |h| h.state == lightseek_bus::HealthState::Running.code()).is_some());
    bus.send(l, r);
    bridge.terminate();
    let status = bridge.wait_timeout(5 * S).or_panic("no exit after SIGTERM");
    assert_eq!(status.code(), Some(0), "log:\n{}", bridge.stderr_text());
    let writes: Vec<Rx> = device.records().into_iter().filter(|r| r.write().is_some()).collect();
    let n = writes.len();
    assert!(n >= 2);
    assert_eq!(writes[n - 2].opencr_velocity(), Some((0, 0)), "second-to-last write: {:?}", writes[n - 2]);
    assert!(writes[n - 1].is_write(149, &[0]), "last write: {:?}", writes[n - 1]);
    let stopping = bus.health_where(2 * S, |h| h.state == lightseek_bus::HealthState::Stopping.code());
    assert!(stopping.is_some(), "no Stopping health record");
}
