//! `--timing-log`: every `$LUX` line is logged as written before the reader got it, and every
//! wheel-command write is logged as received between its send and its reply.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod common;

use std::time::Duration;

use common::{DxlHost, Sim, frame, open_port, read_for};
use lightseek_dxl::table::opencr;
use lightseek_lux::{Event, LineParser, ParserConfig, Record};

#[test]
fn lines_in_and_commands_out_are_logged_with_their_times() {
    let dir = lightseek_testkit::temp_dir("tb3-sim");
    let log_path = dir.path().join("timing.csv");
    let log_arg = log_path.to_string_lossy().into_owned();
    let mut sim = Sim::start("opencr", &["--timing-log", &log_arg]);

    let mut light = open_port(&sim.light);
    let chunks = read_for(&mut light, Duration::from_millis(600));
    let mut host = DxlHost::open(&sim.motor);
    let mut sent = Vec::new();
    for i in 0..10i32 {
        let mut data = [0u8; opencr::CMD_VELOCITY_LEN as usize];
        data[..4].copy_from_slice(&i.to_le_bytes());
        let f = frame(|b| lightseek_dxl::instruction::write(b, opencr::ID, opencr::CMD_VELOCITY_ADDRESS, &data));
        let t_sent = lightseek_runtime::clock::monotonic_ns();
        let replies = host.transact(&f, 1);
        let t_reply = lightseek_runtime::clock::monotonic_ns();
        assert_eq!(replies.len(), 1, "no reply to command write {i}");
        sent.push((t_sent, t_reply));
        // Not a command: must not be logged.
        let hb = frame(|b| lightseek_dxl::instruction::write(b, opencr::ID, opencr::HEARTBEAT.address, &[i as u8]));
        assert_eq!(host.transact(&hb, 1).len(), 1);
    }
    let status = sim.stop();
    assert!(status.success(), "{status:?}");

    let timing =
        lightseek_tb3_sim::timing::parse(&std::fs::read_to_string(&log_path).expect("timing log")).expect("parses");
    // Each line the reader got: logged as written at or before the chunk that completed it.
    let mut parser = LineParser::new(ParserConfig::default());
    let mut checked = 0;
    for (t_read, bytes) in &chunks {
        parser.push_bytes(bytes, &mut |e| {
            if let Event::Line(Record::Sample { seq, .. }) = e {
                let written = timing.lines.iter().rev().find(|(s, _)| *s == seq).map(|(_, t)| *t);
                let written = written.unwrap_or_else(|| panic!("line {seq} read but not in the timing log"));
                assert!(written <= *t_read, "line {seq} logged at {written}, after it was read at {t_read}");
                assert!(
                    *t_read - written < 500_000_000,
                    "line {seq}: {} ms from write to read",
                    (*t_read - written) / 1_000_000
                );
                checked += 1;
            }
        });
    }
    assert!(checked >= 10, "only {checked} lines read in 0.6 s");
    // Exactly the ten command writes, each inside its own transaction.
    assert_eq!(timing.commands.len(), 10, "{:?}", timing.commands);
    for (t, (sent_ns, reply_ns)) in timing.commands.iter().zip(&sent) {
        assert!(sent_ns <= t && t <= reply_ns, "arrival {t} outside [{sent_ns}, {reply_ns}]");
    }
}
