//! Shared test helpers: owned copies of events and line builders.
#![allow(dead_code, clippy::expect_used)]

use lightseek_lux::{
    Event, LineParser, MAX_FORMATTED_LEN, Record, RejectKind, ResetReason, SensorKind, format_boot, format_error,
    format_sample,
};

/// An [`Event`] that owns its strings, so tests can collect and compare them.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Ev {
    Sample { seq: u32, device_ms: u32, value: f64 },
    Boot { version: String, kind: String, rate_hz: f64 },
    DeviceError { seq: u32, device_ms: u32, code: u32 },
    Gap { expected_seq: u32, got_seq: u32, missed: u32 },
    Reset(ResetReason),
    Rejected(RejectKind),
}

impl From<Event<'_>> for Ev {
    fn from(event: Event<'_>) -> Self {
        match event {
            Event::Line(Record::Sample { seq, device_ms, value }) => Ev::Sample { seq, device_ms, value },
            Event::Line(Record::Boot { version, kind, rate_hz }) => {
                Ev::Boot { version: version.to_owned(), kind: kind.as_wire().to_owned(), rate_hz }
            }
            Event::Line(Record::DeviceError { seq, device_ms, code }) => Ev::DeviceError { seq, device_ms, code },
            Event::Gap { expected_seq, got_seq, missed } => Ev::Gap { expected_seq, got_seq, missed },
            Event::Reset { reason } => Ev::Reset(reason),
            Event::Rejected(kind) => Ev::Rejected(kind),
        }
    }
}

/// Feeds `bytes` in one call and returns the events.
pub(crate) fn feed(parser: &mut LineParser, bytes: &[u8]) -> Vec<Ev> {
    let mut events = Vec::new();
    parser.push_bytes(bytes, &mut |e| events.push(Ev::from(e)));
    events
}

/// Feeds `bytes` one call per byte and returns the events.
pub(crate) fn feed_bytewise(parser: &mut LineParser, bytes: &[u8]) -> Vec<Ev> {
    let mut events = Vec::new();
    for &b in bytes {
        parser.push_bytes(&[b], &mut |e| events.push(Ev::from(e)));
    }
    events
}

/// A sample line exactly as the formatter writes it.
pub(crate) fn sample_line(seq: u32, device_ms: u32, value: f64) -> Vec<u8> {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    let n = format_sample(seq, device_ms, value, &mut buf).expect("sample fits");
    buf[..n].to_vec()
}

/// A BH1750 boot banner.
pub(crate) fn boot_line(rate_hz: f64) -> Vec<u8> {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    let n = format_boot("1.0.0", SensorKind::Bh1750, rate_hz, &mut buf).expect("banner fits");
    buf[..n].to_vec()
}

/// A device error line.
pub(crate) fn error_line(seq: u32, device_ms: u32, code: u32) -> Vec<u8> {
    let mut buf = [0u8; MAX_FORMATTED_LEN];
    let n = format_error(seq, device_ms, code, &mut buf).expect("error line fits");
    buf[..n].to_vec()
}

/// `$<body>*XX` plus `terminator` with a correct checksum, for any body bytes at all.
pub(crate) fn raw_frame(body: &[u8], terminator: &[u8]) -> Vec<u8> {
    let mut line = vec![b'$'];
    line.extend_from_slice(body);
    line.extend_from_slice(format!("*{:02X}", lightseek_lux::checksum(body)).as_bytes());
    line.extend_from_slice(terminator);
    line
}

pub(crate) fn sample(seq: u32, device_ms: u32, value: f64) -> Ev {
    Ev::Sample { seq, device_ms, value }
}
