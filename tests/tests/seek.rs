//! `lightseek seek` reaches a real lightseekd over iceoryx2 and `lightseek status` shows the
//! mode: the wiring of the operating modes (their behaviour is tested on the harness,
//! crates/harness/tests/stack/modes.rs).

use std::time::Duration;

use lightseek_testkit::bus::unique_names;
use lightseek_testkit::process::{Finished, Output, Spawn};

fn lightseek(args: &[&str]) -> Finished {
    Spawn::bin("lightseek").args(args).run(Duration::from_secs(30))
}

fn mode_line(status: &Finished) -> String {
    let text = &status.stdout;
    text.lines()
        .find(|l| l.trim_start().starts_with("mode "))
        .unwrap_or_else(|| panic!("no mode line: {text}"))
        .to_owned()
}

#[test]
fn seek_start_and_pause_reach_the_daemon_and_status_shows_the_mode() {
    let names = unique_names("ls-seek");
    let prefix = names.prefix();
    // The shipped default: paused at boot.
    let mut daemon =
        Spawn::bin("lightseekd").args(["--prefix", prefix, "--log-level", "warn"]).stderr(Output::Null).spawn();
    std::thread::sleep(Duration::from_millis(500));
    let status = lightseek(&["status", "--prefix", prefix, "--window", "1"]);
    assert!(status.status.success(), "{}", status.stderr);
    let paused = mode_line(&status);
    assert!(paused.contains("paused") && paused.contains("(boot)"), "{paused}");
    assert!(status.stdout.contains("STOPPED"), "paused commands zero flagged STOPPED: {}", status.stdout);

    let start = lightseek(&["seek", "start", "--prefix", prefix]);
    assert!(start.status.success(), "{} {}", start.stdout, start.stderr);
    assert_eq!(start.stdout.trim(), "start: accepted, paused -> seeking");
    let seeking = mode_line(&lightseek(&["status", "--prefix", prefix, "--window", "1"]));
    assert!(seeking.contains("seeking") && seeking.contains("last request start from cli: accepted"), "{seeking}");

    let resume = lightseek(&["seek", "resume", "--prefix", prefix]);
    assert_eq!(resume.stdout.trim(), "resume: unchanged, already seeking", "{}", resume.stderr);
    let pause = lightseek(&["seek", "pause", "--prefix", prefix]);
    assert_eq!(pause.stdout.trim(), "pause: accepted, seeking -> paused", "{}", pause.stderr);
    daemon.stop(Duration::from_secs(5));

    // No daemon: said, not waited on forever.
    let none = lightseek(&["seek", "start", "--prefix", prefix, "--timeout", "0.5"]);
    assert!(!none.status.success());
    assert!(none.stderr.contains("no lightseekd answered"), "{}", none.stderr);
}
