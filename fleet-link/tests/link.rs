//! Two fleet links on this machine over Zenoh TCP on localhost, each on its own bus prefix,
//! fed by a stand-in daemon: each robot's accepted messages arrive on the other's
//! `fleet_peer` in its own frame; a link killed and restarted is seen leaving and coming
//! back; `fleet-link status` shows both; and the link holds no port a motor listens to.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a panic is the failure report

use std::net::TcpListener;
use std::path::Path;
use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{MessagingPattern, Service};
use lightseek_bus::{EstimateFlags, FleetPeer, GradientEstimate, Ipc, PeerFlags};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::bus::TestBus;
use lightseek_testkit::process::{Spawn, TestProcess};
use lightseek_testkit::temp::temp_dir;
use lightseek_testkit::wait::Deadline;

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn config(dir: &Path, name: &str, id: u16, x_m: f64, y_m: f64, heading_deg: f64) -> std::path::PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let text = format!(
        "[robot]\nid = {id}\nx_m = {x_m}\ny_m = {y_m}\nheading_deg = {heading_deg}\n\
         start_position_error_m = 0.0\nstart_heading_error_deg = 0.0\nwheel_radius_error = 0.0\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn link(cfg: &Path, prefix: &str, listen: u16, connect: Option<u16>) -> TestProcess {
    let mut s = Spawn::bin("fleet-link")
        .arg("--config")
        .arg(cfg)
        .args(["--prefix", prefix, "--log-level", "info"])
        .arg("--listen")
        .arg(format!("tcp/127.0.0.1:{listen}"));
    if let Some(c) = connect {
        s = s.arg("--connect").arg(format!("tcp/127.0.0.1:{c}"));
    }
    s.spawn()
}

/// A daemon's estimate: the sensor point 1 m ahead of the start, gradient straight ahead.
fn estimate(t0_ns: u64) -> GradientEstimate {
    let now = monotonic_ns();
    GradientEstimate {
        t_ns: now,
        t_sample_ns: now - 2_000_000,
        t0_ns,
        x_m: 1.0,
        theta_rad: 0.0,
        value_raw: 150.0,
        f: 150f64.ln(),
        grad_x: 0.8,
        p_xx: 0.01,
        p_yy: 0.02,
        flags: EstimateFlags::VALID,
        ..GradientEstimate::zeroed()
    }
}

#[test]
fn two_links_share_over_tcp_and_survive_a_restart() {
    let dir = temp_dir("fleet-link");
    let (a_bus, b_bus) = (TestBus::new("fl-a"), TestBus::new("fl-b"));
    // Robot 1 at (3, -0.5), robot 2 at (3, 0.5), both facing the lamp at the origin.
    let a_cfg = config(dir.path(), "a", 1, 3.0, -0.5, 180.0);
    let b_cfg = config(dir.path(), "b", 2, 3.0, 0.5, 180.0);
    let (pa, pb) = (free_port(), free_port());
    let a_est = a_bus.publish(a_bus.names().estimate());
    let b_est = b_bus.publish(b_bus.names().estimate());
    let a_peers = a_bus.subscribe(a_bus.names().fleet_peer());
    let b_peers = b_bus.subscribe(b_bus.names().fleet_peer());
    let mut a = link(&a_cfg, a_bus.prefix(), pa, None);
    let mut b = link(&b_cfg, b_bus.prefix(), pb, Some(pa));

    // Feed both "daemons" at 50 Hz until each link has placed the other.
    let take = |sub: &lightseek_bus::TopicSubscriber<FleetPeer>, out: &mut Vec<FleetPeer>| {
        while let Ok(Some(p)) = sub.receive() {
            out.push(p);
        }
    };
    let (mut at_a, mut at_b) = (Vec::new(), Vec::new());
    let feed_until = |what: &str,
                      secs: u64,
                      at_a: &mut Vec<FleetPeer>,
                      at_b: &mut Vec<FleetPeer>,
                      done: &dyn Fn(&[FleetPeer], &[FleetPeer]) -> bool| {
        let end = Deadline::after(Duration::from_secs(secs));
        while !done(at_a, at_b) {
            assert!(!end.passed(), "{what}: not within {secs} s\n--- a ---\n{}\n", "(see stderr)");
            a_est.send(estimate(7)).unwrap();
            b_est.send(estimate(9)).unwrap();
            std::thread::sleep(Duration::from_millis(20));
            take(&a_peers, at_a);
            take(&b_peers, at_b);
        }
    };
    feed_until("both placed", 20, &mut at_a, &mut at_b, &|a, b| a.len() >= 10 && b.len() >= 10);
    // Robot 2 sits at (2, 0.5) in the shared frame: (1, -1) in robot 1's frame; robot 1 at
    // (2, -0.5): (1, 1) in robot 2's. Their gradients point the same way as their own.
    let p = at_a.last().unwrap();
    assert_eq!(p.robot_id, 2);
    assert!((p.x_m - 1.0).abs() < 1e-5 && (p.y_m + 1.0).abs() < 1e-5, "({}, {})", p.x_m, p.y_m);
    assert!((p.grad_x - 0.8).abs() < 1e-5 && p.grad_y.abs() < 1e-5);
    assert!((p.light - 150.0).abs() < 1e-3);
    assert_eq!(p.flags, PeerFlags::POSITION_VALID | PeerFlags::ESTIMATE_VALID);
    assert!(p.age_ns < 500_000_000, "age {} ms", p.age_ns / 1_000_000);
    let q = at_b.last().unwrap();
    assert_eq!(q.robot_id, 1);
    assert!((q.x_m - 1.0).abs() < 1e-5 && (q.y_m - 1.0).abs() < 1e-5, "({}, {})", q.x_m, q.y_m);
    // About 10 Hz: in the run so far the sequence numbers rise by one per message.
    let seqs: Vec<u32> = at_a.iter().map(|p| p.peer_seq).collect();
    assert!(seqs.windows(2).all(|w| w[1] > w[0]), "{seqs:?}");

    // The status tool sees both robots, alive.
    let status = Spawn::bin("fleet-link")
        .args(["status", "--window-s", "1.5"])
        .arg("--connect")
        .arg(format!("tcp/127.0.0.1:{pa}"))
        .run(Duration::from_secs(30));
    assert_eq!(status.code(), Some(0), "{}", status.all_output());
    for id in ["1", "2"] {
        let row = status.stdout.lines().find(|l| l.split_whitespace().next() == Some(id));
        let row = row.unwrap_or_else(|| panic!("no row for robot {id}:\n{}", status.stdout));
        assert_eq!(row.split_whitespace().nth(1), Some("yes"), "{row}");
    }

    // Kill robot 2's link: robot 1's link sees its token go, and no more of its messages.
    b.kill();
    b.wait_timeout(Duration::from_secs(5));
    let end = Deadline::after(Duration::from_secs(10));
    while !a.stderr_text().contains("robot=2 alive=false") {
        assert!(!end.passed(), "link 1 never saw robot 2 leave:\n{}", a.stderr_text());
        a_est.send(estimate(7)).unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    at_a.clear();
    take(&a_peers, &mut at_a);
    std::thread::sleep(Duration::from_millis(300));
    at_a.clear();
    take(&a_peers, &mut at_a);
    assert!(at_a.is_empty(), "messages from a dead link: {at_a:?}");

    // Restart it: robot 1's link accepts it again from its new boot's first messages.
    let mut b = link(&b_cfg, b_bus.prefix(), pb, Some(pa));
    feed_until("robot 2 back", 20, &mut at_a, &mut at_b, &|a, _| a.len() >= 5);
    assert!(at_a.iter().all(|p| p.robot_id == 2));
    assert!(at_a.first().unwrap().peer_seq <= 10, "the restarted link counts from 1 again: {:?}", at_a.first());

    for (name, p) in [("a", &mut a), ("b", &mut b)] {
        p.terminate();
        let s = p.wait_timeout(Duration::from_secs(10));
        assert_eq!(s.and_then(|s| s.code()), Some(0), "link {name}:\n{}", p.stderr_text());
    }
    assert!(a.stderr_text().contains("fleet link stopped"), "{}", a.stderr_text());

    // Read-only: the link opened no service a motor or the daemon's requests listen on.
    let config = lightseek_bus::iceoryx2::config::Config::global_config();
    for name in [a_bus.names().wheel_cmd().data_name(), a_bus.names().manual_cmd().data_name()] {
        assert!(!Ipc::does_exist(name, config, MessagingPattern::PublishSubscribe).unwrap(), "{name:?}");
    }
    assert!(
        !Ipc::does_exist(a_bus.names().mode_request().data_name(), config, MessagingPattern::PublishSubscribe).unwrap()
    );
}

#[test]
fn a_bad_config_is_refused_naming_the_key() {
    let dir = temp_dir("fleet-link-bad");
    let no_id = dir.path().join("no-id.toml");
    std::fs::write(&no_id, "[robot]\nx_m = 1.0\n").unwrap();
    let r = Spawn::bin("fleet-link").arg("--config").arg(&no_id).run(Duration::from_secs(10));
    assert_eq!(r.code(), Some(2));
    assert!(r.stderr.contains("`robot.id`"), "{}", r.stderr);
    let r =
        Spawn::bin("fleet-link").args(["--robot-id", "3", "--listen", "udp/0.0.0.0:7447"]).run(Duration::from_secs(10));
    assert_eq!(r.code(), Some(2));
    assert!(r.stderr.contains("`zenoh.listen`") && r.stderr.contains("TCP and TLS only"), "{}", r.stderr);
    let bad_key = dir.path().join("typo.toml");
    std::fs::write(&bad_key, "[robot]\nid = 1\n[zenoh]\nconect = []\n").unwrap();
    let r = Spawn::bin("fleet-link").arg("--config").arg(&bad_key).run(Duration::from_secs(10));
    assert_eq!(r.code(), Some(2));
    assert!(r.stderr.contains("conect"), "{}", r.stderr);
    let r = Spawn::bin("fleet-link").args(["status"]).run(Duration::from_secs(10));
    assert_eq!(r.code(), Some(2));
    assert!(r.stderr.contains("--connect"), "{}", r.stderr);
}
