//! The real bus ports: what the driver publishes arrives, numbered; sending adds no
//! allocation of ours to iceoryx2's.

use lightseek_bus::{Health, HealthState, LightFlags, LightSample, ProcessKind};
use lightseek_sensor_driver::bus::BusPorts;
use lightseek_sensor_driver::sink::Sink;
use lightseek_testkit::bus::{subscriber, test_node, unique_names};
use lightseek_testkit::ok;

fn light(device_seq: u32) -> LightSample {
    LightSample {
        seq: 0,
        t_read_ns: 5,
        device_seq,
        device_ms: device_seq * 10,
        value: 2.5,
        flags: LightFlags::AFTER_GAP,
        _pad: 0,
        t_publish_ns: 0,
    }
}

#[test]
fn samples_and_health_arrive_numbered_and_sends_allocate_at_most_what_iceoryx2_does() {
    let names = unique_names("lightseek-test-sd-unit");
    let node = test_node("sensor-driver-unit");
    let light_sub = subscriber(&node, names.light());
    let health_sub = subscriber(&node, names.health(ProcessKind::SensorDriver));
    let mut ports = ok(BusPorts::open(&names));

    ok(ports.sample(light(0)));
    ok(ports.health(Health::new(ProcessKind::SensorDriver, HealthState::Running)));
    let mut got = Vec::new();
    while let Some(s) = ok(light_sub.receive()) {
        got.push(s);
    }
    let n = lightseek_testkit::allocations_during(|| {
        for i in 1..=10 {
            ok(ports.sample(light(i)));
        }
    });
    while let Some(s) = ok(light_sub.receive()) {
        got.push(s);
    }
    let seqs: Vec<(u64, u32)> = got.iter().map(|s| (s.seq, s.device_seq)).collect();
    assert_eq!(seqs, (0..=10).map(|i| (u64::from(i) + 1, i)).collect::<Vec<_>>());
    assert!(got.iter().all(|s| s.flags == LightFlags::AFTER_GAP && s.value == 2.5));
    let h = ok(health_sub.receive());
    assert_eq!(h.map(|h| (h.seq, h.health_state())), Some((1, Some(HealthState::Running))));
    // iceoryx2 0.10's own send (send_copy and loan alike) allocates once per sample; the
    // wrapper adds nothing on top.
    assert!(n <= 10, "{n} allocations in 10 sends");
}

#[test]
fn a_second_driver_on_the_same_prefix_is_refused() {
    let names = unique_names("lightseek-test-sd-unit");
    let _first = ok(BusPorts::open(&names));
    let second = BusPorts::open(&names);
    let e = second.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains(names.prefix()), "{e}");
}
