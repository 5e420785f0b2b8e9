//! TopicPublisher / TopicSubscriber: round trips of every payload, numbering, events.

use std::sync::mpsc;
use std::time::Duration;

use lightseek_bus::{
    CommandFlags, EscTelemetry, Health, HealthState, LightFlags, LightSample, ProcessKind, TelemetryFlags, Topic,
    TopicPublisher, TopicSubscriber, WheelCommand, WheelState, WheelStateFlags, names::Endpoint, payload::counters,
};

use lightseek_testkit::bus::{test_node as node, unique_names};
use lightseek_testkit::{Deadline, ok};

/// Generous bound for a wake-up that should be immediate; only reached on failure.
const WAKE_TIMEOUT: Duration = Duration::from_secs(10);

/// Publishes `value` from one node and receives it on another; returns what arrived.
fn round_trip<T: Topic + PartialEq>(endpoint: &Endpoint<T>, value: T) -> T {
    let rx_node = node("rx");
    let tx_node = node("tx");
    let sub = ok(TopicSubscriber::open(&rx_node, endpoint));
    let publisher = ok(TopicPublisher::open(&tx_node, endpoint));
    assert_eq!(publisher.last_seq(), 0);
    assert_eq!(ok(publisher.send(value)), 1);
    assert_eq!(publisher.last_seq(), 1);
    let events = ok(sub.take_events());
    assert_eq!(events.samples_sent, 1, "{events:?}");
    let got = ok(sub.receive());
    assert!(ok(sub.receive()).is_none(), "exactly one sample");
    match got {
        Some(v) => v,
        None => panic!("no sample on {endpoint:?}"),
    }
}

#[test]
fn light_sample_round_trip() {
    let n = unique_names("lightseek-test");
    let sent = LightSample {
        seq: 999, // overwritten by the publisher
        t_read_ns: 123_456_789_012,
        device_seq: 4_000_000_000,
        device_ms: 77_000,
        value: 512.25,
        flags: LightFlags::FIRST_AFTER_RESET | LightFlags::AFTER_GAP,
        _pad: 0,
        t_publish_ns: 123_456_800_000,
    };
    let got = round_trip(n.light(), sent);
    assert_eq!(got, LightSample { seq: 1, ..sent });
}

#[test]
fn wheel_command_round_trip() {
    let n = unique_names("lightseek-test");
    let sent = WheelCommand {
        seq: 0,
        t_ns: 2_000_000_001,
        t_sample_ns: 1_999_000_000,
        t_tick_ns: 1_999_500_000,
        left_radps: -3.5,
        right_radps: 6.25,
        linear_mps: 0.05,
        angular_radps: 1.25,
        flags: CommandFlags::SATURATED,
        _pad: 0,
    };
    let got = round_trip(n.wheel_cmd(), sent);
    assert_eq!(got, WheelCommand { seq: 1, ..sent });
}

#[test]
fn wheel_state_round_trip() {
    let n = unique_names("lightseek-test");
    let sent = WheelState {
        seq: 0,
        t_ns: 3_000_000_000,
        left_ticks: -123_456,
        right_ticks: 2_147_483_647,
        left_radps: 0.5,
        right_radps: -0.75,
        flags: WheelStateFlags::WATCHDOG_ZEROED | WheelStateFlags::TORQUE_OFF,
        _pad: 0,
        t_cmd_written_ns: 2_999_999_000,
        cmd_seq_applied: 41,
    };
    let got = round_trip(n.wheel_state(), sent);
    assert_eq!(got, WheelState { seq: 1, ..sent });
}

#[test]
fn esc_telemetry_round_trip() {
    let n = unique_names("lightseek-test");
    let sent = EscTelemetry {
        seq: 0,
        t_ns: 10,
        tick: 11,
        t_sample_ns: 12,
        f: 9.5,
        fx: 0.25,
        fy: -0.125,
        a_x: 1.0,
        a_y: 0.5,
        grad_x: -1.5,
        grad_y: 2.5,
        j_x: 0.015,
        j_y: 0.0995,
        ux_mps: 0.1,
        uy_mps: -0.2,
        theta_rad: 3.0,
        overruns: 13,
        filter_resets: 14,
        flags: TelemetryFlags::GEKF_UPDATED | TelemetryFlags::OVERRUN,
        tick_cost_ns: 15,
        t0_ns: 16,
        light_seq: 17,
        wheel_seq: 18,
        light_count: 19,
        _pad: 0,
        t_tick_ns: 20,
    };
    let got = round_trip(n.telemetry(), sent);
    assert_eq!(got, EscTelemetry { seq: 1, ..sent });
}

#[test]
fn health_round_trip_for_every_process() {
    let n = unique_names("lightseek-test");
    for process in ProcessKind::ALL {
        let mut sent = Health::new(process, HealthState::Running);
        sent.t_ns = 5;
        sent.fault = lightseek_bus::payload::fault::INPUT_STALE;
        sent.counters = [1, 2, 3, 4, 5, 6, 7, u64::MAX];
        sent.counters[counters::daemon::OVERRUNS] = 99;
        let got = round_trip(n.health(process), sent);
        assert_eq!(got, Health { seq: 1, ..sent });
        assert_eq!(got.process_kind(), Some(process));
    }
}

#[test]
fn seq_counts_up_and_receive_preserves_order() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let tx = node("tx");
    let sub = ok(TopicSubscriber::open(&rx, n.light()));
    let publisher = ok(TopicPublisher::open(&tx, n.light()));
    for i in 0..5u32 {
        let s = LightSample { device_seq: i, ..LightSample::zeroed() };
        assert_eq!(ok(publisher.send(s)), u64::from(i) + 1);
    }
    let got: Vec<(u64, u32)> = std::iter::from_fn(|| ok(sub.receive())).map(|s| (s.seq, s.device_seq)).collect();
    assert_eq!(got, vec![(1, 0), (2, 1), (3, 2), (4, 3), (5, 4)]);
}

#[test]
fn receive_latest_keeps_the_newest() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let tx = node("tx");
    let sub = ok(TopicSubscriber::open(&rx, n.wheel_state()));
    let publisher = ok(TopicPublisher::open(&tx, n.wheel_state()));
    assert_eq!(ok(sub.receive_latest()), None);
    for ticks in [10, 20, 30] {
        ok(publisher.send(WheelState { left_ticks: ticks, ..WheelState::zeroed() }));
    }
    let latest = ok(sub.receive_latest());
    assert_eq!(latest.map(|l| (l.value.seq, l.value.left_ticks, l.skipped)), Some((3, 30, 2)));
    assert_eq!(ok(sub.receive_latest()), None);
}

#[test]
fn subscriber_sees_publisher_connect_and_disconnect() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let sub = ok(TopicSubscriber::open(&rx, n.wheel_cmd()));
    assert!(ok(sub.take_events()).is_empty());
    {
        let tx = node("tx");
        let _publisher = ok(TopicPublisher::open(&tx, n.wheel_cmd()));
        let e = ok(sub.take_events());
        assert_eq!((e.publisher_connected, e.publisher_disconnected), (1, 0), "{e:?}");
    }
    let e = ok(sub.take_events());
    assert_eq!(e.publisher_disconnected, 1, "{e:?}");
    assert!(e.publisher_gone());
}

#[test]
fn notify_wakes_a_blocked_listener_in_another_thread() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let sub = ok(TopicSubscriber::open(&rx, n.light()));
    let (go_tx, go_rx) = mpsc::channel::<()>();
    let prefix = n.prefix().to_owned();
    // The publisher lives in its own thread with its own node (iceoryx2 ipc ports are not
    // Send); the main thread blocks in the listener until the publisher's events arrive.
    let producer = std::thread::spawn(move || {
        let names = ok(lightseek_bus::ServiceNames::new(&prefix));
        let tx = node("tx");
        let publisher = ok(TopicPublisher::open(&tx, names.light()));
        ok(publisher.send(LightSample { value: 42.0, ..LightSample::zeroed() }));
        // Stay alive until the main thread has seen the sample, then drop (disconnect).
        go_rx.recv_timeout(WAKE_TIMEOUT).ok();
    });

    let mut seen = lightseek_bus::EventSummary::default();
    let woken_by = Deadline::after(WAKE_TIMEOUT);
    while seen.samples_sent == 0 {
        assert!(!woken_by.passed(), "listener not woken within {WAKE_TIMEOUT:?}");
        let e = ok(sub.wait_events(woken_by.remaining()));
        seen.samples_sent += e.samples_sent;
        seen.publisher_connected += e.publisher_connected;
    }
    assert_eq!(seen.publisher_connected, 1);
    let sample = ok(sub.receive());
    assert_eq!(sample.map(|s| (s.seq, s.value)), Some((1, 42.0)));

    go_tx.send(()).unwrap();
    // A wake may carry no event (or only late ones): keep waiting, up to the timeout overall.
    let deadline = Deadline::after(WAKE_TIMEOUT);
    let mut gone = lightseek_bus::EventSummary::default();
    while !gone.publisher_gone() && !deadline.passed() {
        let e = ok(sub.wait_events(deadline.remaining()));
        gone.publisher_disconnected += e.publisher_disconnected;
        gone.publisher_dead += e.publisher_dead;
    }
    assert!(gone.publisher_gone(), "no disconnect event: {gone:?}");
    assert!(producer.join().is_ok());
}

#[test]
fn wait_events_times_out_empty_without_a_publisher() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let sub = ok(TopicSubscriber::open(&rx, n.telemetry()));
    let t0 = std::time::Instant::now();
    let e = ok(sub.wait_events(Duration::from_millis(20)));
    assert!(e.is_empty());
    assert!(t0.elapsed() >= Duration::from_millis(15));
}

#[test]
fn a_wait_shorter_than_a_microsecond_returns_instead_of_blocking_for_good() {
    // iceoryx2's own timed wait made these a socket timeout of 0 us, which means forever;
    // wait_events' ppoll takes them as they are.
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let n = unique_names("lightseek-test");
        let node = node("rx");
        let sub = ok(TopicSubscriber::open(&node, n.telemetry()));
        for ns in [0, 1, 999] {
            let e = ok(sub.wait_events(Duration::from_nanos(ns)));
            assert!(e.is_empty());
        }
        tx.send(()).ok();
    });
    assert!(rx.recv_timeout(WAKE_TIMEOUT).is_ok(), "a sub-microsecond wait blocked");
}

#[test]
fn samples_sent_before_the_publisher_left_stay_readable_once_connected() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let sub = ok(TopicSubscriber::open(&rx, n.light()));
    {
        let tx = node("tx");
        let publisher = ok(TopicPublisher::open(&tx, n.light()));
        ok(publisher.send(LightSample::zeroed()));
        // The subscriber connects to the publisher's memory on its first receive.
        assert_eq!(ok(sub.receive()).map(|s| s.seq), Some(1));
        ok(publisher.send(LightSample::zeroed()));
        ok(publisher.send(LightSample::zeroed()));
    }
    let e = ok(sub.take_events());
    assert!(e.publisher_gone(), "{e:?}");
    let rest: Vec<u64> = std::iter::from_fn(|| ok(sub.receive())).map(|s| s.seq).collect();
    assert_eq!(rest, vec![2, 3]);
}
