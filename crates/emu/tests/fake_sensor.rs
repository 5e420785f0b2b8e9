//! The fake sensor's lines: banner, samples, and each light fault's effect on the stream.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_emu::sensor::{Emitted, FakeSensor, GARBAGE_LEN, LightFaults, MAX_OUTPUT_LEN};
use lightseek_lux::{ParserConfig, Record, parse_line};

fn emit(s: &mut FakeSensor, t: f64, v: f64, f: LightFaults) -> Option<Vec<u8>> {
    let mut out = [0u8; MAX_OUTPUT_LEN];
    match s.emit(t, v, f, &mut out).expect("formats") {
        Emitted::Nothing => None,
        Emitted::Bytes(n) => Some(out[..n].to_vec()),
    }
}

fn sample(line: &[u8]) -> (u32, u32, f64) {
    match parse_line(line, &ParserConfig::default()) {
        Ok(Record::Sample { seq, device_ms, value }) => (seq, device_ms, value),
        other => panic!("not a sample: {other:?} {:?}", String::from_utf8_lossy(line)),
    }
}

#[test]
fn banner_then_numbered_samples_on_the_device_clock() {
    let mut s = FakeSensor::new(50.0, 0.0, 1);
    let mut out = [0u8; MAX_OUTPUT_LEN];
    let n = s.banner(&mut out).expect("banner");
    assert!(
        matches!(parse_line(&out[..n], &ParserConfig::default()), Ok(Record::Boot { rate_hz, .. }) if rate_hz == 50.0)
    );
    let a = emit(&mut s, 0.0, 105.5, LightFaults::default()).expect("line");
    let b = emit(&mut s, 0.02, 106.25, LightFaults::default()).expect("line");
    assert!(a.starts_with(b"$LUX,0,0,105.50*") && a.ends_with(b"\r\n"), "{:?}", String::from_utf8_lossy(&a));
    assert_eq!(sample(&a), (0, 0, 105.5));
    assert_eq!(sample(&b), (1, 20, 106.25));
}

#[test]
fn faults_shape_the_stream() {
    let mut s = FakeSensor::new(50.0, 0.0, 1);
    let drop = LightFaults { drop: true, ..LightFaults::default() };
    assert_eq!(emit(&mut s, 0.0, 1.0, drop), None);
    let garbage = emit(&mut s, 0.02, 1.0, LightFaults { garbage: true, ..LightFaults::default() }).expect("bytes");
    assert_eq!(garbage.len(), GARBAGE_LEN);
    let freeze = LightFaults { freeze: true, ..LightFaults::default() };
    let f1 = sample(&emit(&mut s, 0.04, 7.0, freeze).expect("line"));
    let f2 = sample(&emit(&mut s, 0.06, 9.0, freeze).expect("line"));
    assert_eq!((f1, f2), ((2, 40, 7.0), (3, 60, 7.0)), "value frozen, seq advancing");
    let nan = emit(&mut s, 0.08, 9.0, LightFaults { nan: true, ..LightFaults::default() }).expect("line");
    assert!(nan.starts_with(b"$LUX,4,80,nan*"), "{:?}", String::from_utf8_lossy(&nan));
    let body = &nan[1..nan.iter().position(|b| *b == b'*').expect("checksum")];
    let sum = std::str::from_utf8(&nan[nan.len() - 4..nan.len() - 2]).expect("hex");
    assert_eq!(u8::from_str_radix(sum, 16).expect("hex"), lightseek_lux::checksum(body));
    assert_eq!(sample(&emit(&mut s, 0.10, 9.0, LightFaults::default()).expect("line")), (5, 100, 9.0));
}

#[test]
fn reboot_restarts_seq_and_clock() {
    let mut s = FakeSensor::new(50.0, 0.0, 1);
    for i in 0..10 {
        emit(&mut s, f64::from(i) * 0.02, 1.0, LightFaults::default());
    }
    s.reboot(3.0);
    assert_eq!(s.next_seq(), 0);
    assert_eq!(sample(&emit(&mut s, 3.5, 1.0, LightFaults::default()).expect("line")), (0, 500, 1.0));
}

#[test]
fn a_non_finite_reading_is_an_error_not_a_line() {
    let mut s = FakeSensor::new(50.0, 0.0, 1);
    let mut out = [0u8; MAX_OUTPUT_LEN];
    assert!(s.emit(0.0, f64::NAN, LightFaults::default(), &mut out).is_err());
    assert_eq!(s.next_seq(), 1, "its sequence number is used up");
    assert!(FakeSensor::new(f64::INFINITY, 0.0, 1).banner(&mut out).is_err());
}
