//! The real lightseekd process on the bus: commands while samples flow, zero with a stale flag
//! when they stop, resume when they return, ticks locked to the samples' arrival (late ones
//! waited for), a stop command on SIGTERM, and exit codes.

use std::time::{Duration, Instant};

use lightseek_bus::{CommandFlags, LightSample, TopicPublisher, TopicSubscriber, WheelCommand};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::bus::{SubscriberExt, TestBus};
use lightseek_testkit::process::{Finished, Output, Spawn, TestProcess};
use lightseek_testkit::{ok, temp_dir};

fn spawn(prefix: &str, extra: &[&str]) -> TestProcess {
    Spawn::bin("lightseekd")
        .args(["--prefix", prefix, "--rate-hz", "100", "--log-level", "warn", "--start-mode", "seeking"])
        .args(extra)
        .stdout(Output::Null)
        .stderr(Output::Inherit)
        .spawn()
}

/// SIGTERM, and the exit code within 5 s (`None`: it had to be killed).
fn terminate(child: &mut TestProcess) -> Option<i32> {
    child.stop(Duration::from_secs(5)).and_then(|s| s.code())
}

/// `lightseekd` with `args`, run to its exit.
fn run<S: AsRef<std::ffi::OsStr>>(args: impl IntoIterator<Item = S>) -> Finished {
    Spawn::bin("lightseekd").args(args).run(Duration::from_secs(30))
}

/// The daemon's stale-sample timeout here (3 periods of the default 50 Hz sensor).
const SAMPLE_TIMEOUT_NS: u64 = 60_000_000;

/// Publishes samples every 20 ms for `dur` and collects the commands seen meanwhile; the read
/// stamp of every sample sent goes to `sent`.
fn feed(
    light: &TopicPublisher<LightSample>,
    cmds: &TopicSubscriber<WheelCommand>,
    dur: Duration,
    publish: bool,
    t: &mut f64,
    sent: &mut Vec<u64>,
) -> Vec<(Instant, WheelCommand)> {
    let end = Instant::now() + dur;
    let mut out = Vec::new();
    let mut next = Instant::now();
    while Instant::now() < end {
        if publish && Instant::now() >= next {
            next += Duration::from_millis(20);
            *t += 0.02;
            let mut s = LightSample::zeroed();
            s.t_read_ns = monotonic_ns();
            sent.push(s.t_read_ns);
            s.value = 100.0 + 30.0 * (*t * 0.9).sin();
            ok(light.send(s));
        }
        out.extend(cmds.drain().into_iter().map(|c| (Instant::now(), c)));
        std::thread::sleep(Duration::from_millis(2));
    }
    out
}

#[test]
fn commands_stop_when_light_stops_and_resume_when_it_returns() {
    let bus = TestBus::new("ls-daemon-test");
    let light = bus.publish(bus.names().light());
    let cmds = bus.subscribe(bus.names().wheel_cmd());
    let mut child = spawn(bus.prefix(), &[]);
    let mut t = 0.0;
    let mut sent = Vec::new();

    // Wait for the daemon's first command (it is stale until samples arrive).
    let start = Instant::now();
    let mut first = Vec::new();
    while first.is_empty() && start.elapsed() < Duration::from_secs(10) {
        first = feed(&light, &cmds, Duration::from_millis(100), true, &mut t, &mut sent);
    }
    assert!(!first.is_empty(), "no command from lightseekd within 10 s");

    let flowing = feed(&light, &cmds, Duration::from_secs(2), true, &mut t, &mut sent);
    assert!(flowing.len() > 100, "only {} commands in 2 s at 100 Hz", flowing.len());
    let moving = flowing.iter().filter(|(_, c)| !c.is_zero_speed()).count();
    // A stale command is wrong only if a sample was sent within the timeout before its tick:
    // on a loaded machine this test's own feeder can fall silent for longer, and then the
    // daemon is right to stop.
    let unexplained = flowing
        .iter()
        .filter(|(_, c)| c.flags.contains(CommandFlags::STALE_INPUT))
        .filter(|(_, c)| {
            sent.iter().rev().find(|t| **t <= c.t_tick_ns).is_some_and(|t| c.t_tick_ns - t <= SAMPLE_TIMEOUT_NS)
        })
        .count();
    let fresh = flowing.iter().filter(|(_, c)| !c.flags.contains(CommandFlags::STALE_INPUT)).count();
    assert!(moving > fresh / 2, "{moving} of {fresh} commands on fresh input move");
    assert!(unexplained < 5, "{unexplained} stale commands while samples flowed within the timeout");

    // Samples stop: zero commands flagged stale follow within the 60 ms timeout (+ margin).
    let stopped_at = Instant::now();
    let silent = feed(&light, &cmds, Duration::from_secs(1), false, &mut t, &mut sent);
    let first_stale = silent
        .iter()
        .find(|(_, c)| c.flags.contains(CommandFlags::STALE_INPUT))
        .map(|(at, _)| at.duration_since(stopped_at))
        .expect("daemon must flag stale input");
    assert!(first_stale < Duration::from_millis(500), "stopped after {first_stale:?}");
    let tail = &silent[silent.len() / 2..];
    assert!(tail.iter().all(|(_, c)| c.is_zero_speed() && c.flags.contains(CommandFlags::STALE_INPUT)));
    eprintln!("stale stop after {first_stale:?}");

    // Samples return: motion resumes.
    let resumed = feed(&light, &cmds, Duration::from_secs(1), true, &mut t, &mut sent);
    assert!(resumed.iter().any(|(_, c)| !c.is_zero_speed()), "did not resume");

    assert_eq!(terminate(&mut child), Some(0));
    let last = cmds.drain().into_iter().last().expect("a final command");
    assert!(last.is_zero_speed() && last.flags.contains(CommandFlags::STOPPED), "{last:?}");
}

#[test]
fn ticks_lock_to_the_samples_and_wait_for_a_late_one() {
    // The feeder and the daemon under SCHED_FIFO, as deployed, where the OS permits: on a
    // loaded machine the normal scheduler delays both by milliseconds (a suite run with two
    // CPU hogs: 213 of 288 within 2.5 ms), which is the scheduler's doing, not the lock's.
    let fifo = lightseek_testkit::rt::fifo_as_deployed("the normal scheduler's delays");
    let bus = TestBus::new("ls-daemon-lock");
    let light = bus.publish(bus.names().light());
    let cmds = bus.subscribe(bus.names().wheel_cmd());
    let mut child = spawn(bus.prefix(), if fifo { &["--fifo-priority", "50"] } else { &[] });
    // 50 Hz on an absolute schedule; every 25th sample (4 %, fewer than the lock's 5 % above
    // its point) comes 0.8 ms late, within the daemon's 1.25 ms late wait.
    const LATE_NS: u64 = 800_000;
    let start_ns = monotonic_ns() + 200_000_000;
    let mut late_stamps = Vec::new();
    let mut on_time = Vec::new();
    let mut commands = Vec::new();
    for k in 0..400_u64 {
        let late = k % 25 == 12;
        lightseek_runtime::sleep_until_ns(start_ns + k * 20_000_000 + if late { LATE_NS } else { 0 });
        let mut s = LightSample::zeroed();
        s.t_read_ns = monotonic_ns();
        s.value = 100.0 + 30.0 * (k as f64 * 0.02 * 0.9).sin();
        ok(light.send(s));
        // After the lock's acquisition (2 s).
        if k >= 100 {
            if late { late_stamps.push(s.t_read_ns) } else { on_time.push(s.t_read_ns) }
        }
        commands.extend(cmds.drain());
    }
    std::thread::sleep(Duration::from_millis(50));
    commands.extend(cmds.drain());
    assert_eq!(terminate(&mut child), Some(0));
    // Each sample's age when its first command was computed.
    let age = |stamp: &u64| commands.iter().find(|c| c.t_sample_ns == *stamp).map(|c| c.t_tick_ns - stamp);
    let within =
        |stamps: &[u64], bound_ns: u64| stamps.iter().filter(|s| age(s).is_some_and(|a| a <= bound_ns)).count();
    // Free-running, a sample waits 0-10 ms for its tick (a quarter within 2.5 ms); a late
    // sample that is not waited for misses its tick and waits ~9 ms.
    let (fresh, n) = (within(&on_time, 2_500_000), on_time.len());
    let (waited, m) = (within(&late_stamps, 2_500_000), late_stamps.len());
    eprintln!("within 2.5 ms: {fresh} of {n} on time, {waited} of {m} late (SCHED_FIFO: {fifo})");
    if !fifo {
        return;
    }
    assert!(fresh * 10 >= n * 8, "{fresh} of {n} samples used within 2.5 ms");
    assert!(waited * 10 >= m * 6, "{waited} of {m} late samples used within 2.5 ms");
}

#[test]
fn bad_configuration_exits_2_naming_the_problem() {
    let dir = temp_dir("lightseekd-test");
    let cfg = dir.path().join("bad.toml");
    for (text, needle) in
        [("rate_hz = 5000.0\n", "rate_hz"), ("rate_hzz = 100.0\n", "rate_hzz"), ("preset = \"seed-sim\"\n", "TB3")]
    {
        std::fs::write(&cfg, text).unwrap();
        let out = run([std::ffi::OsStr::new("--config"), cfg.as_os_str()]);
        assert_eq!(out.code(), Some(2), "{text}");
        assert!(out.stderr.contains(needle), "{text}: {}", out.stderr);
    }
    let out = run(["--preset", "nope"]);
    assert_eq!(out.code(), Some(2));
    let out = run(["--help"]);
    assert!(out.status.success() && out.stdout.contains("--rate-hz"));
}
