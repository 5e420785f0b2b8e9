//! After a failure: the demo names a hung (SIGSTOP) or killed process, stops, exits non-zero
//! and still writes its report; `lightseek status` reports a hung process as failed, finds
//! the stack when none runs under its prefix, and names the bus owner to a user who is not;
//! a hung daemon, bridge or driver stops feeding systemd's watchdog and shows as failed.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::time::{Duration, Instant};

use lightseek_bus::ProcessKind;
use lightseek_lab_stack::stack::{MotorKind, Proc, Stack, StackOptions};
use lightseek_testkit::bus::unique_names;
use lightseek_testkit::process::{Output, Spawn, TestProcess, bin_path};
use lightseek_testkit::{temp_dir, wait_until};
use lightseek_tests::{logs, remove_run_dir, stack_config};
use rustix::process::{Pid, Signal, kill_process};

/// Generous bounds: a debug build on a loaded two-core machine.
const UP: Duration = Duration::from_secs(60);

/// A /proc `stat` line (`pid (comm) state ppid ...`) split into the command name and what
/// follows it, from the state on. The name is in parentheses and may hold spaces.
fn split_stat(stat: &str) -> Option<(&str, &str)> {
    stat.split_once(" (")?.1.rsplit_once(") ")
}

/// Sends `signal` to `pid` (a process of this test's stack or demo).
fn send(pid: i32, signal: Signal) {
    let target = Pid::from_raw(pid).unwrap_or_else(|| panic!("{pid} is not a pid"));
    kill_process(target, signal).unwrap_or_else(|e| panic!("kill({pid}, {signal:?}): {e}"));
}

/// The pid of the child of `parent` whose command name is `comm`.
fn child_pid(parent: u32, comm: &str) -> Option<i32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: i32 = e.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
        let (name, rest) = split_stat(&stat)?;
        let ppid: u32 = rest.split_whitespace().nth(1)?.parse().ok()?;
        (ppid == parent && comm.starts_with(name)).then_some(pid)
    })
}

/// A demo under its own prefix, its output in memory; waits until the stack publishes health.
fn demo(name: &str, out: &Path) -> (TestProcess, String) {
    let prefix = unique_names(name).prefix().to_owned();
    let demo = Spawn::bin("lightseek-lab")
        .args(["demo", "--duration", "120", "--out"])
        .arg(out)
        .args(["--prefix", &prefix])
        .stdout(Output::Buffer)
        .stderr(Output::Buffer)
        .spawn();
    let node = lightseek_testkit::bus::test_node(&format!("{name}-probe"));
    let names = lightseek_bus::ServiceNames::new(&prefix).unwrap();
    let subs: Vec<_> =
        ProcessKind::ALL.iter().map(|k| lightseek_testkit::bus::subscriber(&node, names.health(*k))).collect();
    let mut seen = [false; 4];
    wait_until("every process of the demo publishes health", UP, Duration::from_millis(100), || {
        for (i, s) in subs.iter().enumerate() {
            while let Ok(Some(_)) = s.receive() {
                seen[i] = true;
            }
        }
        seen.iter().all(|s| *s)
    });
    (demo, prefix)
}

fn summary(out: &Path) -> String {
    std::fs::read_to_string(out.join("summary.json")).expect("summary.json written")
}

#[test]
fn the_demo_names_a_hung_process_stops_and_still_writes_its_report() {
    let dir = temp_dir("demo-hang");
    let (demo, prefix) = demo("ls-demo-hang", dir.path());
    let bridge = child_pid(demo.pid(), "motor-bridge").expect("motor-bridge runs under the demo");
    // SIGSTOP hangs it on purpose.
    send(bridge, Signal::STOP);
    let done = demo.finish(UP);
    assert!(!done.status.success(), "the demo must fail: {}", done.all_output());
    assert!(done.stdout.contains(&format!("bus prefix {prefix}")), "{}", done.stdout);
    assert!(done.stderr.contains("motor-bridge failed") && done.stderr.contains("no health"), "{}", done.stderr);
    let s = summary(dir.path());
    assert!(s.contains("\"ended\": \"failed\""), "{s}");
    assert!(s.contains("\"process\": \"motor-bridge\"") && s.contains("\"kind\": \"hang\""), "{s}");
    assert!(s.contains(&format!("\"prefix\": \"{prefix}\"")), "{s}");
    let trace = std::fs::read_to_string(dir.path().join("trace.csv")).expect("trace.csv written");
    assert!(trace.lines().count() > 10, "trace.csv has the rows up to the failure");
    assert!(dir.path().join("path.png").exists(), "figures written");
}

#[test]
fn the_demo_names_a_killed_process_and_its_signal() {
    let dir = temp_dir("demo-kill");
    let (demo, _) = demo("ls-demo-kill", dir.path());
    let daemon = child_pid(demo.pid(), "lightseekd").expect("lightseekd runs under the demo");
    send(daemon, Signal::KILL);
    let done = demo.finish(UP);
    assert!(!done.status.success(), "{}", done.all_output());
    assert!(done.stderr.contains("lightseekd failed") && done.stderr.contains("signal 9 (SIGKILL)"), "{}", done.stderr);
    let s = summary(dir.path());
    assert!(s.contains("\"process\": \"lightseekd\"") && s.contains("\"kind\": \"signal\""), "{s}");
    assert!(s.contains("\"signal\": 9"), "{s}");
    assert!(dir.path().join("trace.csv").exists());
}

#[test]
fn status_reports_a_hung_process_and_finds_the_stack_from_another_prefix() {
    let cfg = stack_config("status-hang", "tb3", MotorKind::Opencr);
    let mut stack = Stack::start(cfg.clone()).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    let status = |args: &[&str]| Spawn::bin("lightseek").arg("status").args(args).run(UP);
    // Up: every process is running.
    wait_until("status sees the stack running", UP, Duration::from_millis(500), || {
        let out = status(&["--prefix", &cfg.prefix, "--window", "2.5"]);
        ["sensor_driver", "daemon", "motor_bridge", "sim"]
            .iter()
            .all(|p| out.stdout.lines().any(|l| l.trim_start().starts_with(p) && l.contains("Running")))
    });
    // A wrong prefix: says so and lists this stack among the live ones.
    let out = status(&["--prefix", "ls-no-such-stack", "--window", "0.5"]);
    assert!(!out.status.success());
    assert!(out.stderr.contains("no lightseek stack runs under prefix `ls-no-such-stack`"), "{}", out.stderr);
    assert!(out.stderr.contains(&format!("lightseek status --prefix {}", cfg.prefix)), "{}", out.stderr);
    // Hang the bridge: status reports it failed, the others still running.
    let bridge = stack.pid(Proc::MotorBridge).expect("bridge running") as i32;
    send(bridge, Signal::STOP);
    let out = status(&["--prefix", &cfg.prefix, "--window", "2.5"]);
    let line = |p: &str| out.stdout.lines().find(|l| l.trim_start().starts_with(p)).unwrap_or_default().to_owned();
    assert!(line("motor_bridge").contains("FAILED"), "{}", out.stdout);
    assert!(line("sim").contains("Running"), "{}", out.stdout);
    // Continue it so the stack stops cleanly.
    send(bridge, Signal::CONT);
    stack.stop();
    remove_run_dir(&cfg);
}

#[test]
fn status_run_by_another_user_names_the_bus_owner_and_the_sudo_command() {
    // Needs root (to become another user) and runuser; elsewhere there is nothing to check.
    let root = std::fs::metadata("/proc/self").map(|m| std::os::unix::fs::MetadataExt::uid(&m) == 0).unwrap_or(false);
    if !root || !Path::new("/usr/sbin/runuser").exists() {
        eprintln!("skipped: needs root and runuser");
        return;
    }
    // The bus directory exists once any node did.
    let _node = lightseek_testkit::bus::test_node("ls-owner-probe");
    // A copy of the binary that user `nobody` may run.
    let dir = temp_dir("status-user");
    let bin = dir.path().join("lightseek");
    std::fs::copy(bin_path("lightseek"), &bin).unwrap();
    for p in [dir.path(), bin.as_path()] {
        std::fs::set_permissions(p, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    }
    let out = Spawn::path("/usr/sbin/runuser").args(["-u", "nobody", "--"]).arg(&bin).arg("status").run(UP);
    assert!(!out.status.success());
    assert!(out.stderr.contains("belongs to user `root`"), "{}", out.stderr);
    assert!(out.stderr.contains("sudo -u root lightseek status"), "{}", out.stderr);
}

/// `WATCHDOG=1` messages each socket received within `window` (and all queued at its end), in
/// socket order. A zero window only drains what is queued.
fn watchdog_pings(sockets: &[UnixDatagram], window: Duration) -> Vec<usize> {
    let mut counts = vec![0; sockets.len()];
    let end = Instant::now() + window;
    let mut buf = [0u8; 512];
    loop {
        for (i, s) in sockets.iter().enumerate() {
            while let Ok(n) = s.recv(&mut buf) {
                counts[i] += usize::from(String::from_utf8_lossy(&buf[..n]).lines().any(|l| l == "WATCHDOG=1"));
            }
        }
        if Instant::now() >= end {
            return counts;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// True once every thread of `pid` is stopped by a signal (state `T` in /proc).
fn all_threads_stopped(pid: i32) -> bool {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else { return false };
    tasks.filter_map(Result::ok).all(|t| {
        let stat = std::fs::read_to_string(t.path().join("stat")).unwrap_or_default();
        split_stat(&stat).is_some_and(|(_, rest)| rest.starts_with('T'))
    })
}

#[test]
fn a_hung_daemon_bridge_or_driver_stops_its_watchdog_and_shows_as_failed() {
    let hung = [Proc::Daemon, Proc::MotorBridge, Proc::SensorDriver];
    let cfg = stack_config("hang-each", "tb3", MotorKind::Opencr);
    std::fs::create_dir_all(&cfg.run_dir).unwrap();
    // One notify socket per process plays systemd's; WatchdogSec=1s: a ping every 0.5 s.
    let mut options = StackOptions::default();
    let sockets: Vec<UnixDatagram> = hung
        .iter()
        .map(|p| {
            let path = cfg.run_dir.join(format!("{}.notify", p.binary()));
            let socket = UnixDatagram::bind(&path).unwrap();
            socket.set_nonblocking(true).unwrap();
            options.env.push((*p, "NOTIFY_SOCKET".into(), path.display().to_string()));
            options.env.push((*p, "WATCHDOG_USEC".into(), "1000000".into()));
            socket
        })
        .collect();
    let mut stack = Stack::start_with(cfg.clone(), options).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    wait_until("every process feeds its watchdog", UP, Duration::from_millis(100), || {
        watchdog_pings(&sockets, Duration::from_millis(1200)).iter().all(|n| *n >= 1)
    });
    for (i, p) in hung.iter().enumerate() {
        let pid = stack.pid(*p).expect("running") as i32;
        // SIGSTOP hangs it on purpose.
        send(pid, Signal::STOP);
        // A ping sent just before the stop may still be queued: count only from the stop on.
        wait_until("the process to stop", UP, Duration::from_millis(1), || all_threads_stopped(pid));
        watchdog_pings(&sockets, Duration::ZERO);
        // A status listening past the 2 s health silence (a stopped publisher delivers no
        // history to a new subscriber, so a shorter window cannot tell), while the sockets
        // listen: systemd (WatchdogSec=1s) would have killed it by now.
        let status = Spawn::bin("lightseek")
            .args(["status", "--prefix", &cfg.prefix, "--window", "2.5"])
            .stdout(Output::Buffer)
            .stderr(Output::Buffer)
            .spawn();
        let pings = watchdog_pings(&sockets, Duration::from_millis(2300));
        assert_eq!(pings[i], 0, "{} hung but pinged the watchdog: {pings:?}", p.binary());
        for (j, q) in hung.iter().enumerate().filter(|(j, _)| *j != i) {
            assert!(pings[j] >= 1, "{} stopped pinging while {} was hung: {pings:?}", q.binary(), p.binary());
        }
        let out = status.finish(UP);
        let segment = lightseek_tests::health_segment(*p);
        let line = out.stdout.lines().find(|l| l.trim_start().starts_with(segment)).unwrap_or_default();
        assert!(line.contains("FAILED"), "{} hung, status says:\n{}", p.binary(), out.stdout);
        // It runs on and pings again.
        send(pid, Signal::CONT);
        wait_until("the continued process pings again", UP, Duration::from_millis(10), || {
            watchdog_pings(&sockets, Duration::from_millis(600))[i] >= 1
        });
    }
    stack.stop();
    remove_run_dir(&cfg);
}
