//! The driver against scripted ports and a fake clock: reconnect backoff, stream restart
//! and the sample mapping, without a pty.

use std::cell::Cell;
use std::collections::VecDeque;
use std::io;

use lightseek_bus::{Health, LightFlags, LightSample};
use lightseek_device::{Backoff, LightPort};
use lightseek_lux::{MAX_FORMATTED_LEN, ParserConfig, format_sample};
use lightseek_sensor_driver::driver::{Driver, Step};
use lightseek_sensor_driver::health::LinkState;
use lightseek_sensor_driver::link::{LinkLost, OpenPortError};
use lightseek_sensor_driver::ports::DriverPorts;

const MS: u64 = 1_000_000;

thread_local! {
    static NOW_NS: Cell<u64> = const { Cell::new(1_000 * MS) };
}

fn now_ns() -> u64 {
    NOW_NS.with(Cell::get)
}

fn advance_ms(ms: u64) {
    NOW_NS.with(|t| t.set(t.get() + ms * MS));
}

/// One scripted read result.
enum Read {
    Bytes(Vec<u8>),
    Error(io::ErrorKind),
    Eof,
}

/// Scripted ports: opens succeed while `present`; every open port reads from the same
/// script; sent samples are numbered and kept; the clock is the thread's fake one.
struct Fake {
    present: bool,
    attempts: u32,
    open: bool,
    reads: VecDeque<Read>,
    samples: Vec<LightSample>,
    refuse: bool,
}

impl Fake {
    fn new() -> Self {
        Self { present: true, attempts: 0, open: false, reads: VecDeque::new(), samples: Vec::new(), refuse: false }
    }

    fn push(&mut self, read: Read) {
        self.reads.push_back(read);
    }
}

impl LightPort for Fake {
    type OpenError = OpenPortError;

    fn open_port(&mut self) -> Result<(), OpenPortError> {
        self.attempts += 1;
        if self.present {
            self.open = true;
            Ok(())
        } else {
            Err(OpenPortError::Missing { port: "/dev/fake".into() })
        }
    }

    fn read_port(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        assert!(self.open, "read while closed");
        match self.reads.pop_front() {
            Some(Read::Bytes(bytes)) => {
                let n = bytes.len().min(buf.len());
                buf[..n].copy_from_slice(&bytes[..n]);
                Ok(n)
            }
            Some(Read::Error(kind)) => Err(io::Error::from(kind)),
            Some(Read::Eof) => Ok(0),
            None => Err(io::Error::from(io::ErrorKind::WouldBlock)),
        }
    }

    fn close_port(&mut self) {
        self.open = false;
    }

    fn port_name(&self) -> &str {
        "/dev/fake"
    }
}

impl DriverPorts for Fake {
    type Error = &'static str;
    type Light = Self;

    fn light_port(&mut self) -> &mut Self {
        self
    }

    fn send_sample(&mut self, mut sample: LightSample) -> Result<(), &'static str> {
        if self.refuse {
            return Err("refused");
        }
        sample.seq = self.samples.len() as u64 + 1;
        self.samples.push(sample);
        Ok(())
    }

    fn send_health(&mut self, _health: Health) -> Result<(), &'static str> {
        Ok(())
    }

    fn now_ns(&mut self) -> u64 {
        now_ns()
    }
}

fn line(seq: u32, device_ms: u32, value: f64) -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    match format_sample(seq, device_ms, value, &mut out) {
        Ok(n) => out[..n].to_vec(),
        Err(e) => panic!("{e}"),
    }
}

fn driver() -> Driver {
    Driver::new(ParserConfig::default(), Backoff::from_ms(100, 1_000))
}

fn connected(p: &mut Fake) -> Driver {
    let mut d = driver();
    if let Err(e) = d.try_connect(now_ns(), p) {
        panic!("{e}");
    }
    d
}

#[test]
fn chunk_samples_carry_the_read_time_and_fields() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    let mut two = line(0, 10, 1.5);
    two.extend(line(1, 20, 2.25));
    let len = two.len();
    p.push(Read::Bytes(two));
    assert!(matches!(d.step(now_ns(), &mut p), Step::Data { bytes } if bytes == len));
    advance_ms(7);
    p.push(Read::Bytes(line(2, 30, 3.0)));
    let _ = d.step(now_ns(), &mut p);
    let t0 = p.samples[0].t_read_ns;
    let got: Vec<_> = p.samples.iter().map(|s| (s.seq, s.device_seq, s.device_ms, s.value, s.flags)).collect();
    assert_eq!(
        got,
        [
            (1, 0, 10, 1.5, LightFlags::FIRST_AFTER_RESET),
            (2, 1, 20, 2.25, LightFlags::NONE),
            (3, 2, 30, 3.0, LightFlags::NONE)
        ]
    );
    assert_eq!(p.samples[1].t_read_ns, t0);
    assert_eq!(p.samples[2].t_read_ns, t0 + 7 * MS);
    assert_eq!(d.counters().samples_published, 3);
    assert!(matches!(d.step(now_ns(), &mut p), Step::Idle));
}

#[test]
fn a_line_split_over_reads_gets_the_time_of_the_read_that_completes_it() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    let l = line(5, 50, 9.0);
    p.push(Read::Bytes(l[..8].to_vec()));
    let _ = d.step(now_ns(), &mut p);
    assert!(p.samples.is_empty());
    advance_ms(3);
    let t_complete = now_ns();
    p.push(Read::Bytes(l[8..].to_vec()));
    let _ = d.step(now_ns(), &mut p);
    assert_eq!(p.samples.len(), 1);
    assert_eq!(p.samples[0].t_read_ns, t_complete);
}

#[test]
fn read_error_drops_the_link_and_reconnects_with_backoff() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    p.push(Read::Bytes(line(5, 50, 1.0)));
    p.push(Read::Bytes(b"$LUX,6,60,1.0".to_vec())); // cut off by the unplug
    p.push(Read::Error(io::ErrorKind::BrokenPipe));
    let _ = d.step(now_ns(), &mut p);
    let _ = d.step(now_ns(), &mut p);
    let lost_at = now_ns();
    assert!(matches!(d.step(now_ns(), &mut p), Step::Lost(LinkLost::Read(_))));
    assert!(!d.is_connected());
    assert_eq!(d.link_state(now_ns()), LinkState::Disconnected);
    assert_eq!(d.counters().read_errors, 1);

    // Not due yet: the first delay is reconnect_min_ms.
    p.present = false;
    assert!(matches!(d.step(now_ns(), &mut p), Step::Waiting { until_ns } if until_ns == lost_at + 100 * MS));
    advance_ms(100);
    let failed_at = now_ns();
    assert!(matches!(d.step(now_ns(), &mut p), Step::OpenFailed(OpenPortError::Missing { .. })));
    assert!(matches!(d.step(now_ns(), &mut p), Step::Waiting { until_ns } if until_ns == failed_at + 200 * MS));
    advance_ms(200);
    p.present = true;
    assert!(matches!(d.step(now_ns(), &mut p), Step::Connected));
    assert_eq!(p.attempts, 3);
    assert_eq!(d.counters().reconnects, 1);
    assert_eq!(d.pending_flags(), LightFlags::FIRST_AFTER_RESET);

    // The partial line is gone, the new stream's first bytes (a line's tail) are skipped
    // without a reject, and the sequence starts over: seq 2 after 5 is no reset.
    let mut tail = b"0*00\r\n".to_vec();
    tail.extend(line(2, 20, 4.0));
    p.push(Read::Bytes(tail));
    let _ = d.step(now_ns(), &mut p);
    let last = p.samples.last().copied().unwrap_or_default();
    assert_eq!((last.device_seq, last.value, last.flags), (2, 4.0, LightFlags::FIRST_AFTER_RESET));
    assert_eq!(p.samples.len(), 2);
    assert_eq!(d.parser_stats().resets(), 0);
    assert_eq!(d.parser_stats().rejected_total(), 0);
    assert_eq!(d.parser_stats().joined_bytes, 4);
}

#[test]
fn backoff_resets_only_once_data_flows() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    let mut delays_ms = Vec::new();
    // Opens that work but fail on the first read keep backing off.
    for _ in 0..4 {
        p.push(Read::Error(io::ErrorKind::Other));
        let lost_at = now_ns();
        assert!(matches!(d.step(now_ns(), &mut p), Step::Lost(_)));
        match d.step(now_ns(), &mut p) {
            Step::Waiting { until_ns } => delays_ms.push((until_ns - lost_at) / MS),
            other => panic!("expected to wait, got {other:?}"),
        }
        advance_ms(*delays_ms.last().unwrap_or(&0));
        assert!(matches!(d.step(now_ns(), &mut p), Step::Connected));
    }
    assert_eq!(delays_ms, [100, 200, 400, 800]);
    p.push(Read::Bytes(line(0, 0, 1.0)));
    p.push(Read::Eof);
    let _ = d.step(now_ns(), &mut p);
    let lost_at = now_ns();
    assert!(matches!(d.step(now_ns(), &mut p), Step::Lost(LinkLost::Eof)));
    assert!(matches!(d.step(now_ns(), &mut p), Step::Waiting { until_ns } if until_ns == lost_at + 100 * MS));
    assert_eq!(d.counters().read_errors, 4);
    assert_eq!(d.counters().reconnects, 4);
}

#[test]
fn timeouts_and_interrupts_keep_the_link() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    p.push(Read::Error(io::ErrorKind::Interrupted));
    p.push(Read::Error(io::ErrorKind::WouldBlock));
    for _ in 0..3 {
        assert!(matches!(d.step(now_ns(), &mut p), Step::Idle));
    }
    assert!(d.is_connected());
    assert_eq!(d.counters().read_errors, 0);
}

#[test]
fn missing_at_start_is_an_error_then_step_retries() {
    let mut p = Fake { present: false, ..Fake::new() };
    let mut d = driver();
    assert!(matches!(d.try_connect(now_ns(), &mut p), Err(OpenPortError::Missing { .. })));
    assert!(matches!(d.step(now_ns(), &mut p), Step::Waiting { .. }));
    p.present = true;
    advance_ms(100);
    assert!(matches!(d.step(now_ns(), &mut p), Step::Connected));
    // The first successful open is not a reconnect.
    assert_eq!(d.counters().reconnects, 0);
    assert_eq!(d.counters().opens, 1);
}

#[test]
fn refused_samples_are_counted_not_fatal() {
    let mut p = Fake { refuse: true, ..Fake::new() };
    let mut d = connected(&mut p);
    p.push(Read::Bytes([line(0, 0, 1.0), line(1, 10, 1.0)].concat()));
    let _ = d.step(now_ns(), &mut p);
    assert_eq!(d.counters().publish_errors, 2);
    assert_eq!(d.counters().samples_published, 0);
    assert!(d.is_connected());
}

#[test]
fn arbitrary_bytes_never_panic_and_publish_only_valid_samples() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    // Deterministic pseudo-random bytes with `$` and terminators mixed in.
    let mut x: u32 = 0x1234_5678;
    for _ in 0..200 {
        let mut chunk = Vec::with_capacity(256);
        for _ in 0..256 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            chunk.push(match x % 7 {
                0 => b'$',
                1 => b'\n',
                _ => (x >> 8) as u8,
            });
        }
        p.push(Read::Bytes(chunk));
        let _ = d.step(now_ns(), &mut p);
    }
    p.push(Read::Bytes(line(9, 90, 7.5)));
    let _ = d.step(now_ns(), &mut p);
    let last = p.samples.last().copied().unwrap_or_default();
    assert_eq!((last.device_seq, last.device_ms, last.value), (9, 90, 7.5));
    assert!(p.samples.iter().all(|s| s.value.is_finite() && (0.0..=100_000.0).contains(&s.value)));
    assert_eq!(d.parser_stats().bytes, 200 * 256 + line(9, 90, 7.5).len() as u64);
}

#[test]
fn reading_and_publishing_lines_allocates_nothing() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    p.samples.reserve(1_000);
    // Scripted reads are built up front: 100 chunks of 10 lines, a gap and junk mixed in.
    for chunk in 0..100u32 {
        let mut bytes = Vec::new();
        for i in 0..10u32 {
            let seq = chunk * 12 + i;
            bytes.extend(line(seq, seq * 10, f64::from(seq)));
        }
        bytes.extend(b"junk\r\n$LUX,1,2,nan*00\r\n");
        p.push(Read::Bytes(bytes));
    }
    let n = lightseek_testkit::allocations_during(|| {
        for _ in 0..100 {
            let _ = d.step(now_ns(), &mut p);
        }
    });
    assert_eq!(p.samples.len(), 1_000);
    assert_eq!(p.samples.last().map(|s| s.device_seq), Some(99 * 12 + 9));
    assert_eq!(d.counters().gap_samples, 99);
    assert_eq!(n, 0, "allocations while parsing and publishing 1000 lines");
}

fn boot() -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    match lightseek_lux::format_boot("test-1", lightseek_lux::SensorKind::Bh1750, 50.0, &mut out) {
        Ok(n) => out[..n].to_vec(),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn silence_counts_from_the_last_sample_with_a_longer_grace_after_open_and_boot() {
    let mut p = Fake::new();
    let mut d = connected(&mut p);
    // Opening resets an Arduino: 3 s of grace before "silent".
    advance_ms(2_900);
    assert_eq!(d.link_state(now_ns()), LinkState::Connected);
    advance_ms(200);
    assert_eq!(d.link_state(now_ns()), LinkState::Silent);
    // A sample: 1 s of grace from its read.
    p.push(Read::Bytes(line(0, 0, 1.0)));
    d.step(now_ns(), &mut p);
    assert_eq!(d.link_state(now_ns()), LinkState::Connected);
    advance_ms(1_100);
    assert_eq!(d.link_state(now_ns()), LinkState::Silent);
    // A boot banner (the board reset on its own): 3 s again.
    p.push(Read::Bytes(boot()));
    d.step(now_ns(), &mut p);
    advance_ms(2_900);
    assert_eq!(d.link_state(now_ns()), LinkState::Connected);
    advance_ms(200);
    assert_eq!(d.link_state(now_ns()), LinkState::Silent);
    assert_eq!(p.samples.len(), 1);
}
