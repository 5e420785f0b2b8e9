//! `lightseek status` against a running daemon: rates, ages and health on the live bus.

use std::time::Duration;

use lightseek_testkit::bus::unique_names;
use lightseek_testkit::process::{Output, Spawn};

#[test]
fn status_reports_the_daemons_rate_and_health() {
    let names = unique_names("ls-status");
    // Seeking, so that the missing light shows (paused, the daemon commands zero flagged STOPPED).
    let mut daemon = Spawn::bin("lightseekd")
        .args(["--prefix", names.prefix(), "--log-level", "warn", "--start-mode", "seeking"])
        .stderr(Output::Null)
        .spawn();
    std::thread::sleep(Duration::from_millis(1500));
    let out = Spawn::bin("lightseek")
        .args(["status", "--prefix", names.prefix(), "--window", "2"])
        .run(Duration::from_secs(30));
    daemon.stop(Duration::from_secs(5));
    assert!(out.status.success(), "{}", out.stderr);
    let text = out.stdout;
    let cmd_line = text.lines().find(|l| l.trim_start().starts_with("wheel_cmd")).expect(&text);
    let rate: f64 = cmd_line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect(cmd_line);
    assert!((60.0..=140.0).contains(&rate), "wheel_cmd at {rate} Hz: {text}");
    assert!(cmd_line.contains("STALE_INPUT"), "no light: the daemon must say so: {text}");
    assert!(text.contains("light          silent"), "{text}");
    let daemon_line = text.lines().find(|l| l.trim_start().starts_with("daemon")).expect(&text);
    assert!(daemon_line.contains("input_stale") && daemon_line.contains("TICKS="), "{text}");
}
