//! Three whole robots on this machine that share nothing but Zenoh over TCP on localhost
//! (issue 26 item 6): each its own stack (simulated TB3, sensor driver, motor bridge,
//! lightseekd) on its own bus prefix, its own world (the same lamp), and its own fleet link
//! with explicit endpoints. They find the lamp, keep their distance, and carry on when one
//! link is killed and restarted. Each world is separate, so the robots cannot touch: what
//! keeps them apart is only what crossed the network.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test: a panic is the failure report

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lightseek_bus::{FleetPeer, TopicSubscriber};
use lightseek_lab_stack::stack::{MotorKind, Stack, StackConfig};
use lightseek_lab_stack::truth::{self, TruthRow};
use lightseek_testkit::bus::test_node;
use lightseek_testkit::net::free_tcp_port;
use lightseek_testkit::process::{Spawn, TestProcess};
use lightseek_tests::{logs, remove_run_dir, stack_config};

/// Sensor-point starts in the shared frame (the lamp's foot at the origin), 0.5 m apart on a
/// line 2 m from the lamp; every robot at the stack tests' start heading.
const STARTS: [(f64, f64); 3] = [(2.0, -0.5), (2.0, 0.0), (2.0, 0.5)];
const RUN_S: u64 = 45;
const KILL_AT_S: u64 = 12;
const RESTART_AT_S: u64 = 15;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// `tb3` with the robot's start moved to `(x, y)`.
fn preset(dir: &Path, i: usize, (x, y): (f64, f64)) -> PathBuf {
    let text = std::fs::read_to_string(workspace().join("presets/tb3.toml")).expect("presets/tb3.toml");
    let from = "reference = \"sensor\"\nx_m = 2.0\ny_m = 0.0\n";
    assert!(text.contains(from), "presets/tb3.toml's start moved: update this test");
    let path = dir.join(format!("robot-{i}.toml"));
    std::fs::create_dir_all(dir).expect("run dir");
    std::fs::write(&path, text.replace(from, &format!("reference = \"sensor\"\nx_m = {x}\ny_m = {y}\n")))
        .expect("preset");
    path
}

fn link(cfg: &StackConfig, id: usize, (x, y): (f64, f64), heading_rad: f64, port: u16, connect: &[u16]) -> TestProcess {
    let path = cfg.run_dir.join("fleet-link.toml");
    let text = format!(
        "[robot]\nid = {id}\nx_m = {x}\ny_m = {y}\nheading_deg = {}\nreference = \"sensor\"\n",
        heading_rad.to_degrees()
    );
    std::fs::write(&path, text).expect("link config");
    let mut s = Spawn::bin("fleet-link")
        .arg("--config")
        .arg(&path)
        .args(["--prefix", &cfg.prefix, "--log-level", "info"])
        .arg("--listen")
        .arg(format!("tcp/127.0.0.1:{port}"));
    for c in connect {
        s = s.arg("--connect").arg(format!("tcp/127.0.0.1:{c}"));
    }
    s.spawn()
}

/// Sensor points of two runs at the same monotonic instants (rows 10 ms apart).
fn min_separation(a: &[TruthRow], b: &[TruthRow], from_ns: u64) -> f64 {
    let mut j = 0;
    let mut min = f64::INFINITY;
    for r in a.iter().filter(|r| r.mono_ns >= from_ns) {
        while j + 1 < b.len() && b[j + 1].mono_ns <= r.mono_ns {
            j += 1;
        }
        if let Some(q) = b.get(j).filter(|q| r.mono_ns.abs_diff(q.mono_ns) <= 20_000_000) {
            min = min.min((r.x - q.x).hypot(r.y - q.y));
        }
    }
    min
}

#[test]
fn three_stacks_over_zenoh_find_the_lamp_and_survive_a_link_restart() {
    let node = test_node("fleet-loopback");
    let mut cfgs = Vec::new();
    for (i, start) in STARTS.iter().enumerate() {
        let mut cfg = stack_config(&format!("fleet{}", i + 1), "tb3", MotorKind::Opencr);
        cfg.preset = preset(&cfg.run_dir, i + 1, *start).display().to_string();
        cfg.seed = Some(1 + i as u64);
        cfgs.push(cfg);
    }
    let heading = cfgs[0].start_heading_rad.unwrap_or(0.0);
    let peers: Vec<TopicSubscriber<FleetPeer>> = cfgs
        .iter()
        .map(|c| {
            let names = lightseek_bus::ServiceNames::new(&c.prefix).expect("names");
            TopicSubscriber::open_with_buffer(&node, names.fleet_peer(), 64).expect("fleet_peer")
        })
        .collect();
    let ports: Vec<u16> = (0..3).map(|_| free_tcp_port()).collect();
    let mut stacks: Vec<Stack> =
        cfgs.iter().map(|c| Stack::start(c.clone()).unwrap_or_else(|e| panic!("{e}\n{}", logs(c)))).collect();
    let mut links: Vec<TestProcess> =
        (0..3).map(|i| link(&cfgs[i], i + 1, STARTS[i], heading, ports[i], &ports[..i])).collect();
    let t0 = Instant::now();
    let t0_ns = lightseek_runtime::clock::monotonic_ns();
    // Records each robot's daemon was handed, by sender, before the kill, during and after.
    let mut seen = [[[0u64; 4]; 3]; 3];
    let mut restarted = false;
    while t0.elapsed() < Duration::from_secs(RUN_S) {
        std::thread::sleep(Duration::from_millis(50));
        let s = t0.elapsed().as_secs();
        let phase = if s < KILL_AT_S {
            0
        } else if s < RESTART_AT_S {
            1
        } else {
            2
        };
        for (i, sub) in peers.iter().enumerate() {
            while let Ok(Some(p)) = sub.receive() {
                if let Some(k) = usize::try_from(p.robot_id).ok().filter(|k| (1..=3).contains(k)) {
                    seen[i][k - 1][phase] += 1;
                }
            }
        }
        if s >= KILL_AT_S && !restarted && links[1].is_running() {
            links[1].kill();
        }
        if s >= RESTART_AT_S && !restarted {
            restarted = true;
            links[1] = link(&cfgs[1], 2, STARTS[1], heading, ports[1], &[ports[0]]);
        }
        for (i, st) in stacks.iter_mut().enumerate() {
            let exited = st.exited();
            assert!(exited.is_empty(), "robot {}: {exited:?} exited\n{}", i + 1, logs(&cfgs[i]));
        }
        for (i, l) in links.iter_mut().enumerate() {
            assert!(i == 1 && !restarted || l.is_running(), "link {} exited:\n{}", i + 1, l.stderr_text());
        }
    }
    for (i, st) in stacks.iter_mut().enumerate() {
        for (p, s) in st.stop() {
            assert_eq!(
                s.and_then(|s| s.code()),
                Some(0),
                "robot {}: {} did not exit cleanly\n{}",
                i + 1,
                p.binary(),
                logs(&cfgs[i])
            );
        }
    }
    for (i, l) in links.iter_mut().enumerate() {
        l.terminate();
        let s = l.wait_timeout(Duration::from_secs(10));
        assert_eq!(s.and_then(|s| s.code()), Some(0), "link {}:\n{}", i + 1, l.stderr_text());
    }
    eprintln!(
        "fleet_peer records handed to each daemon [receiver][sender][before kill, link 2 dead, after restart]: {seen:?}"
    );
    // Every daemon heard both others before the kill; robots 1 and 3 kept hearing each
    // other while robot 2's link was dead, and heard robot 2 again after its restart.
    for (i, heard) in seen.iter().enumerate() {
        for (k, from) in heard.iter().enumerate().filter(|(k, _)| *k != i) {
            assert!(from[0] >= 50, "robot {} heard robot {} only {} times before the kill", i + 1, k + 1, from[0]);
            assert!(from[2] >= 100, "robot {} heard robot {} only {} times after the restart", i + 1, k + 1, from[2]);
        }
    }
    assert!(seen[0][2][1] >= 15 && seen[2][0][1] >= 15, "1 and 3 while 2's link was down: {seen:?}");
    // Link 2 dead: robots 1 and 3 get nothing from 2 (allow the last half second of sends).
    assert!(seen[0][1][1] <= 10 && seen[2][1][1] <= 10, "messages from a dead link: {seen:?}");

    let rows: Vec<Vec<TruthRow>> =
        cfgs.iter().map(|c| truth::read(&c.truth_csv()).unwrap_or_else(|e| panic!("{e}\n{}", logs(c)))).collect();
    let finals: Vec<f64> = rows.iter().map(|r| r.last().map_or(f64::NAN, TruthRow::distance)).collect();
    let closest: Vec<f64> =
        rows.iter().map(|r| r.iter().map(TruthRow::distance).fold(f64::INFINITY, f64::min)).collect();
    let mut sep = f64::INFINITY;
    for a in 0..3 {
        for b in (a + 1)..3 {
            sep = sep.min(min_separation(&rows[a], &rows[b], t0_ns));
        }
    }
    eprintln!("final distance to the lamp {finals:.3?} m, closest {closest:.3?} m, min sensor separation {sep:.3} m");
    // One robot takes the source (the loopback's 0.15 m); the others came in from 2.06 m and
    // stopped short of it, where the design parks them (how close, against issue 26's
    // 0.5 m, is the fleet matrix's to judge over many runs); and no two sensor points came
    // closer than the design's 0.30 m, less a margin for the rows' alignment and a loaded
    // machine's late ticks.
    let best = finals.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(best < 0.15, "no robot at the lamp: {finals:?}");
    assert!(finals.iter().all(|d| *d < 1.0), "a robot did not come in: {finals:?}");
    assert!(sep >= 0.25, "sensor points {sep:.3} m apart");
    for c in &cfgs {
        remove_run_dir(c);
    }
}
