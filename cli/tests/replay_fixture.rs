//! Recordings made by earlier versions of the recorder still replay bit for bit.
//!
//! `fixtures/demo-monotonic-2026-12-24.mcap` is a 4 s `lightseek demo --duration 4` recorded
//! by the recorder as it was before its files were stamped with Unix-epoch log times (issue
//! 24): its log times are CLOCK_MONOTONIC and its metadata has no clock anchor. Replay reads
//! the bus's own time stamps from the payloads, never the log time, so the clock change must
//! not move a bit. If the controller's law is changed on purpose, this recording diverges as
//! any recording of the old controller would: say so in the commit and record a new fixture.
//! The recording names its controller (`preset = "tb3"`), and issue 25 retuned that preset and
//! added two rules (the measured noise's prior, the held bound) whose old behaviour a config
//! must now ask for: it replays against the controller it ran, pinned in
//! `fixtures/tb3-2026-12-24-daemon.toml`.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use lightseek::replay;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

#[test]
fn a_recording_from_before_the_epoch_clock_replays_bit_for_bit() {
    let path = fixture("demo-monotonic-2026-12-24.mcap");
    let rec = lightseek_record::open(&path).unwrap();
    assert!(rec.truncated.is_none(), "{:?}", rec.truncated);
    assert!(!rec.metadata.contains_key("clock"), "the fixture predates the clock anchor: {:?}", rec.metadata);
    // Its log times are the monotonic clock's (seconds since boot), not dates.
    let bytes = std::fs::read(&path).unwrap();
    let max_log_ns = mcap::MessageStream::new(&bytes).unwrap().map(|m| m.unwrap().log_time).max().unwrap();
    assert!(max_log_ns < 1_000_000_000 * 86_400 * 365, "log time {max_log_ns} ns is not monotonic");

    let replay::Ticks { ticks, cut } = replay::ticks(&rec).unwrap();
    assert_eq!(cut, 0);
    assert!(ticks.len() >= 300, "{} ticks", ticks.len());
    let ran = fixture("tb3-2026-12-24-daemon.toml");
    let cfg = replay::daemon_config(&rec, Some(&ran), None, None).unwrap();
    let check = replay::check(&ticks, &cfg);
    assert!(
        check.divergence.is_none(),
        "{:?}\nThe recorded controller no longer gives the recorded commands. If the control law (crates/core, \
         crates/control) was changed on purpose, old recordings diverge by design: record a new fixture with \
         `lightseek-lab demo --duration 4 --out /tmp/fx`, replace tests/fixtures/ and drop the checks above that its \
         log times are monotonic (docs/recording.md, Clock).",
        check.divergence
    );
    assert_eq!((check.ticks, check.commands_checked, check.commands_missing), (ticks.len(), ticks.len(), 0));
}
