use lightseek_bus::{LightFlags, LightSample};
use lightseek_lux::{Event, Record, RejectKind, ResetReason, SensorKind};
use lightseek_sensor_driver::stream::SampleStream;

fn sample(seq: u32, device_ms: u32, value: f64) -> Event<'static> {
    Event::Line(Record::Sample { seq, device_ms, value })
}

fn flags_of(s: Option<LightSample>) -> LightFlags {
    match s {
        Some(s) => s.flags,
        None => panic!("expected a sample"),
    }
}

#[test]
fn sample_maps_every_field() {
    let mut stream = SampleStream::new();
    let out = stream.on_event(&sample(7, 1_234, 412.5), 99_000_000_123);
    assert_eq!(
        out,
        Some(LightSample {
            seq: 0,
            t_read_ns: 99_000_000_123,
            device_seq: 7,
            device_ms: 1_234,
            value: 412.5,
            flags: LightFlags::FIRST_AFTER_RESET,
            _pad: 0,
            t_publish_ns: 0,
        })
    );
    // Flags are used up by the sample that carried them.
    assert_eq!(flags_of(stream.on_event(&sample(8, 1_244, 1.0), 1)), LightFlags::NONE);
}

#[test]
fn reset_flags_the_next_sample_only() {
    let mut stream = SampleStream::new();
    let _ = stream.on_event(&sample(10, 100, 1.0), 1);
    assert_eq!(stream.on_event(&Event::Reset { reason: ResetReason::SeqRestart }, 2), None);
    assert_eq!(flags_of(stream.on_event(&sample(0, 5, 1.0), 3)), LightFlags::FIRST_AFTER_RESET);
    assert_eq!(flags_of(stream.on_event(&sample(1, 15, 1.0), 4)), LightFlags::NONE);
}

#[test]
fn banner_and_gap_together_set_both() {
    let mut stream = SampleStream::new();
    let _ = stream.on_event(&sample(4, 40, 1.0), 1);
    let boot = Event::Line(Record::Boot { version: "1.0.0", kind: SensorKind::Bh1750, rate_hz: 100.0 });
    assert_eq!(stream.on_event(&Event::Reset { reason: ResetReason::Banner }, 2), None);
    assert_eq!(stream.on_event(&boot, 2), None);
    assert_eq!(stream.on_event(&Event::Gap { expected_seq: 0, got_seq: 3, missed: 3 }, 3), None);
    assert_eq!(
        flags_of(stream.on_event(&sample(3, 33, 1.0), 3)),
        LightFlags::FIRST_AFTER_RESET | LightFlags::AFTER_GAP
    );
}

#[test]
fn device_error_line_is_a_gap_in_published_samples() {
    let mut stream = SampleStream::new();
    let _ = stream.on_event(&sample(2, 20, 1.0), 1);
    let err = Event::Line(Record::DeviceError { seq: 3, device_ms: 30, code: 2 });
    assert_eq!(stream.on_event(&err, 2), None);
    assert_eq!(flags_of(stream.on_event(&sample(4, 40, 1.0), 3)), LightFlags::AFTER_GAP);
}

#[test]
fn rejects_publish_nothing_and_keep_pending_flags() {
    let mut stream = SampleStream::new();
    for kind in [RejectKind::BadChecksum, RejectKind::NonFinite, RejectKind::Garbage, RejectKind::Duplicate] {
        assert_eq!(stream.on_event(&Event::Rejected(kind), 1), None);
    }
    assert_eq!(stream.pending(), LightFlags::FIRST_AFTER_RESET);
}

#[test]
fn reconnect_sets_first_after_reset() {
    let mut stream = SampleStream::new();
    let _ = stream.on_event(&sample(1, 10, 1.0), 1);
    assert_eq!(stream.pending(), LightFlags::NONE);
    stream.on_connect();
    assert_eq!(flags_of(stream.on_event(&sample(2, 20, 1.0), 2)), LightFlags::FIRST_AFTER_RESET);
}

#[test]
fn non_finite_value_is_never_published() {
    let mut stream = SampleStream::new();
    assert_eq!(stream.on_event(&sample(1, 10, f64::NAN), 1), None);
    assert_eq!(stream.on_event(&sample(1, 10, f64::INFINITY), 1), None);
    assert_eq!(stream.pending(), LightFlags::FIRST_AFTER_RESET);
}
