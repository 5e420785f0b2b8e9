use lightseek_bus::payload::counters::sensor_driver as slot;
use lightseek_bus::payload::fault;
use lightseek_bus::{HealthState, ProcessKind};
use lightseek_lux::ParserStats;
use lightseek_sensor_driver::health::{DriverCounters, LinkState, counter_slots, health_record};

fn stats() -> ParserStats {
    ParserStats {
        bad_checksum: 3,
        garbage: 4,
        overlong: 5,
        malformed: 6,
        duplicate: 7,
        non_finite: 8,
        out_of_range: 9,
        resets_banner: 2,
        resets_seq_restart: 1,
        gaps: 40,
        ..ParserStats::default()
    }
}

fn driver() -> DriverCounters {
    DriverCounters {
        samples_published: 1_000,
        gap_samples: 11,
        publish_errors: 0,
        reconnects: 12,
        read_errors: 13,
        opens: 13,
    }
}

#[test]
fn slots_follow_the_bus_contract() {
    let c = counter_slots(&driver(), &stats());
    assert_eq!(c[slot::SAMPLES_PUBLISHED], 1_000);
    assert_eq!(c[slot::BAD_CHECKSUM], 3);
    assert_eq!(c[slot::BAD_LINE], 4 + 5 + 6 + 7);
    assert_eq!(c[slot::BAD_VALUE], 8 + 9);
    assert_eq!(c[slot::GAPS], 11);
    assert_eq!(c[slot::DEVICE_RESETS], 3);
    assert_eq!(c[slot::RECONNECTS], 12);
    assert_eq!(c[slot::READ_ERRORS], 13);
}

#[test]
fn sums_saturate() {
    let p = ParserStats { garbage: u64::MAX, malformed: 5, ..ParserStats::default() };
    assert_eq!(counter_slots(&DriverCounters::default(), &p)[slot::BAD_LINE], u64::MAX);
}

#[test]
fn record_carries_process_state_fault_and_time() {
    let h = health_record(LinkState::Disconnected, 42, &driver(), &stats());
    assert_eq!(h.process_kind(), Some(ProcessKind::SensorDriver));
    assert_eq!(h.health_state(), Some(HealthState::Degraded));
    assert_eq!(h.fault, fault::DEVICE_DISCONNECTED);
    assert_eq!((h.t_ns, h.seq, h._pad), (42, 0, 0));
    assert_eq!(h.counters, counter_slots(&driver(), &stats()));
    let expected = [
        (LinkState::Starting, HealthState::Starting, fault::NONE),
        (LinkState::Connected, HealthState::Running, fault::NONE),
        (LinkState::Silent, HealthState::Degraded, fault::DEVICE_TIMEOUT),
        (LinkState::Disconnected, HealthState::Degraded, fault::DEVICE_DISCONNECTED),
        (LinkState::Stopping, HealthState::Stopping, fault::NONE),
    ];
    for (link, state, fault_code) in expected {
        assert_eq!(link.codes(), (state, fault_code));
    }
}
