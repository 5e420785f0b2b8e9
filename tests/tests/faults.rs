//! The real-time fault smoke tests, judged from tb3-sim's record of what its motor device was
//! commanded: one kill (lightseekd: the bridge learns of the death from iceoryx2's dead-node
//! event and zeroes the wheels; the restarted daemon rejoins) and one sensor fault (the light
//! pty closed, recreated and re-pointed: the real driver reopens it). They prove the wiring;
//! every link of the safety chain, every sensor and motor-link fault, several seeds and phases
//! are judged in virtual time by crates/harness/tests/stack (safety_chain, sensor_faults,
//! motor_faults, restarts).
//!
//! The stacks run as deployed (SCHED_FIFO where permitted, `start_as_deployed`): the time
//! bounds are the real-time path's, and a loaded machine's normal-priority work (other tests,
//! builds) would otherwise decide them. Where FIFO is refused, the kill test judges only what
//! load cannot break: the wheels stop before the restart, by the link that should stop them.

use std::time::Duration;

use lightseek_lab_stack::stack::{MotorKind, Proc, Stack};
use lightseek_lab_stack::truth::{self, TruthRow, resume_latency_ms, stop_latency_ms};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::Deadline;
use lightseek_tests::{logs, remove_run_dir, stack_config, start_as_deployed};

fn wait(stack: &mut Stack, d: Duration, cfg: &lightseek_lab_stack::stack::StackConfig) {
    let end = Deadline::after(d);
    while !end.passed() {
        std::thread::sleep(Duration::from_millis(50));
        let gone = stack.exited();
        assert!(gone.is_empty(), "{gone:?} exited\n{}", logs(cfg));
    }
}

fn finish(mut stack: Stack, cfg: &lightseek_lab_stack::stack::StackConfig) -> Vec<TruthRow> {
    for (p, s) in stack.stop() {
        assert_eq!(s.and_then(|s| s.code()), Some(0), "{} did not exit cleanly\n{}", p.binary(), logs(cfg));
    }
    truth::read(&cfg.truth_csv()).unwrap_or_else(|e| panic!("{e}\n{}", logs(cfg)))
}

#[test]
fn the_bridge_stops_the_wheels_when_the_daemon_is_killed_and_the_restarted_daemon_rejoins() {
    let cfg = stack_config("kill", "tb3", MotorKind::Opencr);
    let mut stack = start_as_deployed(&cfg).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    let fifo = stack.fifo_refused().is_none();
    if !fifo {
        eprintln!("SCHED_FIFO refused: judging the stop without its time bound");
    }
    wait(&mut stack, Duration::from_secs(5), &cfg);
    let bridge_log = || std::fs::read_to_string(cfg.log(Proc::MotorBridge)).unwrap_or_default();
    let mark = bridge_log().len();
    let killed = monotonic_ns();
    stack.kill(Proc::Daemon, libc::SIGKILL);
    // Long enough for every watchdog, short of systemd's restart.
    std::thread::sleep(Duration::from_millis(1500));
    let restarted = monotonic_ns();
    stack.restart(Proc::Daemon).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    wait(&mut stack, Duration::from_secs(3), &cfg);
    let said = bridge_log().get(mark..).unwrap_or_default().to_owned();
    let rows = finish(stack, &cfg);
    let stop = stop_latency_ms(&rows, killed, restarted);
    let resume = resume_latency_ms(&rows, restarted);
    eprintln!("kill -9 lightseekd: wheels zero after {stop:?} ms, moving again {resume:?} ms after the restart");
    let stop = stop.unwrap_or_else(|| panic!("wheels never stopped before the restart\n{}", logs(&cfg)));
    assert!(said.contains("zeroing the wheels"), "the bridge did not say it stopped the wheels:\n{}", logs(&cfg));
    // The bound is the fallback, which needs no dead-node scan (the scan stops the death in
    // 25-40 ms: `lightseek-lab soak` measures that against its 50 ms target; the harness, 13-20 ms):
    // the bridge's 200 ms command watchdog plus a bridge cycle, and a truth row of slack.
    assert!(!fifo || stop <= 260.0, "the bridge stopped the wheels after {stop:.0} ms (bound 250 ms)");
    let resume = resume.unwrap_or_else(|| panic!("the mission did not resume\n{}", logs(&cfg)));
    assert!(resume <= 2000.0 + 10.0, "after restarting lightseekd: resumed after {resume:.0} ms");
    remove_run_dir(&cfg);
}

#[test]
fn the_light_port_unplugged_stops_the_robot_and_the_replug_brings_it_back() {
    let mut cfg = stack_config("sensor-faults", "tb3", MotorKind::Opencr);
    // The light pty closed at 6 s for 2 s, then recreated and its symlink re-pointed.
    cfg.faults = Some("6:disconnect:2".to_owned());
    let start_ns = monotonic_ns();
    let mut stack = start_as_deployed(&cfg).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    wait(&mut stack, Duration::from_secs(11), &cfg);
    let rows = finish(stack, &cfg);
    let t0 = rows.first().map_or(start_ns, |r| r.mono_ns - (r.t * 1e9) as u64);
    let from = t0 + 6_000_000_000;
    let to = from + 2_000_000_000;
    let stop = stop_latency_ms(&rows, from, to);
    let resume = resume_latency_ms(&rows, to);
    eprintln!("disconnect: stopped {stop:?} ms into the fault, moving {resume:?} ms after it ended");
    // Staleness stops it (60 ms in the harness; a loaded machine's bound, 400 ms); the driver
    // reopens the recreated port with its backoff (250 ms in the harness).
    let stop = stop.unwrap_or_else(|| panic!("the robot never stopped\n{}", logs(&cfg)));
    assert!(stop <= 400.0, "stopped only {stop:.0} ms into the fault");
    let resume = resume.unwrap_or_else(|| panic!("never resumed\n{}", logs(&cfg)));
    assert!(resume <= 1000.0 + 10.0, "resumed {resume:.0} ms after the port came back");
    let driver = std::fs::read_to_string(cfg.log(Proc::SensorDriver)).unwrap_or_default();
    assert!(driver.contains("serial port reopened"), "the driver did not reopen the port:\n{driver}");
    remove_run_dir(&cfg);
}
