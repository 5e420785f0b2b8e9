//! Faults on command: `1:garbage:1,3:nan:1` put garbage and then `nan` lines into the real
//! binary's light stream, at those (device) times.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod common;

use std::time::Duration;

use common::{Sim, open_port, read_for};
use lightseek_lux::{ParserConfig, Record, parse_line};
use lightseek_testkit::pty::Terminal;

/// A complete `$LUX,...,nan*XX` line with a correct checksum.
fn nan_line_ms(line: &[u8]) -> Option<u32> {
    let text = std::str::from_utf8(line).ok()?;
    let frame = text.trim_end();
    let body = frame.strip_prefix('$')?;
    let (body, sum) = body.split_once('*')?;
    let computed = lightseek_lux::checksum(body.as_bytes());
    if u8::from_str_radix(sum, 16).ok()? != computed {
        return None;
    }
    let fields: Vec<&str> = body.split(',').collect();
    match fields.as_slice() {
        ["LUX", _, ms, "nan"] => ms.parse().ok(),
        _ => None,
    }
}

#[test]
fn garbage_then_nan_lines_at_their_times() {
    let mut sim = Sim::start("opencr", &["--faults", "1:garbage:1,3:nan:1"]);
    let mut port = open_port(&sim.light);
    let chunks = read_for(&mut port, Duration::from_millis(5200));
    let status = sim.stop();
    assert!(status.success(), "{status:?}");
    let stream: Vec<u8> = chunks.into_iter().flat_map(|(_, b)| b).collect();

    // Walk the stream: valid samples (ms), nan lines (ms), and where non-ASCII garbage sits.
    let config = ParserConfig::default();
    let mut samples_ms = Vec::new();
    let mut nan_ms = Vec::new();
    let mut garbage_between = Vec::new();
    let mut last_sample_ms = None;
    let mut pos = 0;
    let mut garbage_bytes = 0usize;
    for line in stream.split_inclusive(|b| *b == b'\n') {
        let non_ascii = line.iter().filter(|b| !b.is_ascii()).count();
        if non_ascii > 0 {
            garbage_bytes += non_ascii;
            garbage_between.push(last_sample_ms);
        }
        let start = line.iter().position(|b| *b == b'$').unwrap_or(line.len());
        let frame = &line[start..];
        if let Ok(Record::Sample { device_ms, .. }) = parse_line(frame, &config) {
            samples_ms.push(device_ms);
            last_sample_ms = Some(device_ms);
        } else if let Some(ms) = nan_line_ms(frame) {
            nan_ms.push(ms);
        }
        pos += line.len();
    }
    assert_eq!(pos, stream.len());
    assert!(samples_ms.iter().any(|ms| *ms > 4500), "ran past 4.5 s");

    // Garbage: plenty of non-ASCII bytes, all after a sample before 1 s and before any
    // sample after 2 s, and no valid sample inside (1.02 s, 1.98 s).
    assert!(garbage_bytes > 100, "{garbage_bytes} garbage bytes");
    for after in &garbage_between {
        let after = after.expect("garbage follows some sample");
        assert!((900..=2000).contains(&after), "garbage after the sample at {after} ms");
    }
    assert!(!samples_ms.iter().any(|ms| (1020..=1980).contains(ms)), "valid samples during garbage");
    // Nan: ~50 lines (50 Hz for 1 s), all between 3 s and 4 s, no valid sample in between.
    assert!((40..=60).contains(&nan_ms.len()), "{} nan lines", nan_ms.len());
    assert!(nan_ms.iter().all(|ms| (2990..=4010).contains(ms)), "{nan_ms:?}");
    assert!(!samples_ms.iter().any(|ms| (3020..=3980).contains(ms)), "valid samples during nan");
    // Outside the faults the stream is clean.
    assert!(samples_ms.iter().any(|ms| (2020..=2980).contains(ms)));
}

/// Reads until the port fails or reads end-of-file (the master closed); true if it did
/// within `limit`. A read that returns nothing before its wait is up is the end of file.
fn read_until_gone(port: &mut Terminal, limit: Duration) -> bool {
    let deadline = lightseek_testkit::Deadline::after(limit);
    let mut buf = [0u8; 1024];
    let wait = Duration::from_millis(50);
    while !deadline.passed() {
        let started = std::time::Instant::now();
        match port.read_timeout(&mut buf, wait) {
            Ok(0) if started.elapsed() < wait / 2 => return true,
            Ok(_) => {}
            Err(_) => return true,
        }
    }
    false
}

#[test]
fn disconnect_recreates_the_port_and_reset_restarts_the_sequence() {
    use lightseek_lux::{Event, LineParser, ResetReason};

    let mut sim = Sim::start("opencr", &["--faults", "1:disconnect:1,3:reset:0"]);
    let mut port = open_port(&sim.light);
    assert!(read_until_gone(&mut port, Duration::from_secs(3)), "the reader sees the unplug");
    drop(port);
    common::wait_for(Duration::from_secs(2), || std::fs::symlink_metadata(&sim.light).is_err(), "symlink removed");
    common::wait_for(Duration::from_secs(3), || sim.light.exists(), "symlink back");
    let mut port = open_port(&sim.light);
    let chunks = read_for(&mut port, Duration::from_millis(2000));
    let status = sim.stop();
    assert!(status.success(), "{status:?}");

    // After the replug: banner, samples from a fresh device clock, then the reset's banner
    // and the sequence from 0 again.
    #[derive(Debug, PartialEq)]
    enum Seen {
        Boot,
        Reset,
        Sample(u32, u32),
    }
    let mut seen = Vec::new();
    let mut parser = LineParser::new(ParserConfig::default());
    for (_, bytes) in &chunks {
        parser.push_bytes(bytes, &mut |e| match e {
            Event::Line(Record::Boot { .. }) => seen.push(Seen::Boot),
            Event::Line(Record::Sample { seq, device_ms, .. }) => seen.push(Seen::Sample(seq, device_ms)),
            Event::Reset { reason: ResetReason::Banner } => seen.push(Seen::Reset),
            _ => {}
        });
    }
    assert_eq!(seen.first(), Some(&Seen::Boot), "{seen:?}");
    let Some(Seen::Sample(seq, ms)) = seen.get(1) else { panic!("a sample after the banner: {seen:?}") };
    assert!(*seq < 25 && *ms < 600, "fresh device after the replug: seq {seq} ms {ms}");
    let second = seen.iter().skip(1).position(|s| *s == Seen::Boot).map(|i| i + 1).expect("the reset's banner");
    assert_eq!(seen.get(second - 1).map(|s| matches!(s, Seen::Reset)), Some(true), "{seen:?}");
    let Some(Seen::Sample(seq, ms)) = seen.get(second + 1) else { panic!("sample after the reset: {seen:?}") };
    assert!(*seq == 0 && *ms < 40, "restarted: seq {seq} ms {ms}");
    let before = &seen[..second];
    assert!(before.iter().filter(|s| matches!(s, Seen::Sample(..))).count() > 20, "{before:?}");
}

#[test]
fn motor_faults_spoil_the_replies_in_their_windows() {
    use common::{DxlHost, frame};
    use lightseek_dxl::instruction::ping;

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Outcome {
        Ok,
        BadCrc,
        Silent,
        WrongId,
        StatusError,
    }
    let faults = "1:motor-crc:0.5,2:motor-silent:0.5,3:motor-wrong-id:0.5,4:motor-status-error:0.5";
    let mut sim = Sim::start("opencr", &["--faults", faults]);
    let mut host = DxlHost::open(&sim.motor);
    let mut outcomes = Vec::new();
    while lightseek_runtime::clock::monotonic_ns() < sim.t0_ns + 5_000_000_000 {
        // A late reply to the previous ping (after its 100 ms) belongs to it, not to this one.
        host.transact_within(&[], usize::MAX, Duration::from_millis(2));
        let crc_before = host.bad_crc();
        let sent_ns = lightseek_runtime::clock::monotonic_ns();
        let r = host.transact_within(&frame(|b| ping(b, 200)), 1, Duration::from_millis(100));
        let outcome = match r.first() {
            Some(s) if s.id == 200 && s.error == 0 => Outcome::Ok,
            Some(s) if s.id == 200 && s.params.is_empty() => Outcome::StatusError,
            Some(_) => Outcome::WrongId,
            None if host.bad_crc() > crc_before => Outcome::BadCrc,
            None => Outcome::Silent,
        };
        outcomes.push(((sent_ns - sim.t0_ns) as f64 * 1e-9, outcome));
        std::thread::sleep(Duration::from_millis(30));
    }
    let status = sim.stop();
    assert!(status.success(), "{status:?}");
    let window = |from: f64, to: f64| -> Vec<Outcome> {
        outcomes.iter().filter(|(t, _)| *t >= from && *t < to).map(|(_, o)| *o).collect()
    };
    // No reply within 100 ms proves nothing outside the silent window on a loaded machine (the
    // sim or this thread may have stalled), and a stall can leave a window unsampled: judge
    // every reply that came, in every window; each window sampled twice or more must hold only
    // its outcome, and each fault must have been seen so at least once.
    let mut judged = Vec::new();
    for (from, to, want) in [
        (0.3, 0.9, Outcome::Ok),
        (1.1, 1.4, Outcome::BadCrc),
        (1.6, 1.9, Outcome::Ok),
        (2.1, 2.4, Outcome::Silent),
        (2.6, 2.9, Outcome::Ok),
        (3.1, 3.4, Outcome::WrongId),
        (3.6, 3.9, Outcome::Ok),
        (4.1, 4.4, Outcome::StatusError),
        (4.6, 4.9, Outcome::Ok),
    ] {
        let got: Vec<Outcome> =
            window(from, to).into_iter().filter(|o| want == Outcome::Silent || *o != Outcome::Silent).collect();
        assert!(got.iter().all(|o| *o == want), "{from}-{to} s: expected {want:?}, got {got:?}");
        if got.len() >= 2 {
            judged.push(want);
        }
    }
    for want in [Outcome::BadCrc, Outcome::Silent, Outcome::WrongId, Outcome::StatusError, Outcome::Ok] {
        assert!(judged.contains(&want), "{want:?} never judged (the machine stalled throughout?): {outcomes:?}");
    }
}
