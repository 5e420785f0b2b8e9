//! Two fleet links on this machine over Zenoh TCP on localhost, each on its own bus prefix,
//! fed by a stand-in daemon: each robot's accepted messages arrive on the other's
//! `fleet_peer` in its own frame; a link killed and restarted is seen leaving and coming
//! back; `fleet-link status` shows both; and the link holds no port a motor listens to.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a panic is the failure report

use std::path::Path;
use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{MessagingPattern, Service};
use lightseek_bus::{EstimateFlags, FleetPeer, GradientEstimate, Ipc, PeerFlags};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::bus::TestBus;
use lightseek_testkit::net::free_tcp_port;
use lightseek_testkit::process::{Spawn, TestProcess};
use lightseek_testkit::temp::temp_dir;
use lightseek_testkit::wait::Deadline;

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
    let (pa, pb) = (free_tcp_port(), free_tcp_port());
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

/// Whether python3 has Eclipse Zenoh 1.10 (scripts/setup.sh installs it); says why not.
fn python_zenoh() -> bool {
    let probe = std::process::Command::new("python3")
        .args(["-c", "import importlib.metadata as m, zenoh; print(m.version('eclipse-zenoh'))"])
        .output();
    match probe {
        Ok(o) if o.status.success() && String::from_utf8_lossy(&o.stdout).starts_with("1.10.") => true,
        other => {
            eprintln!(
                "SKIPPED the router interop test: python3 has no eclipse-zenoh 1.10 ({other:?}); \
                 `pip install 'eclipse-zenoh==1.10.*'` or scripts/setup.sh"
            );
            false
        }
    }
}

#[test]
fn two_links_as_clients_of_another_clients_router_and_an_independent_decoder_agree() {
    if !python_zenoh() {
        return;
    }
    let dir = temp_dir("fleet-link-router");
    let (a_bus, b_bus) = (TestBus::new("fl-ra"), TestBus::new("fl-rb"));
    let a_cfg = config(dir.path(), "a", 1, 3.0, -0.5, 180.0);
    let b_cfg = config(dir.path(), "b", 2, 3.0, 0.5, 180.0);
    let port = free_tcp_port();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/router.py");
    let mut router = Spawn::path("python3").arg(&script).arg(port.to_string()).arg("6").spawn();
    let end = Deadline::after(Duration::from_secs(20));
    while !router.stdout_text().contains("READY") {
        assert!(!end.passed() && router.is_running(), "the router did not start:\n{}", router.stderr_text());
        std::thread::sleep(Duration::from_millis(50));
    }
    let client = |cfg: &Path, prefix: &str| {
        Spawn::bin("fleet-link")
            .arg("--config")
            .arg(cfg)
            .args(["--prefix", prefix, "--log-level", "info"])
            .arg("--connect")
            .arg(format!("tcp/127.0.0.1:{port}"))
            .spawn()
    };
    // Client mode from the file: the same config with mode = "client" and nothing to listen on.
    for cfg in [&a_cfg, &b_cfg] {
        let mut text = std::fs::read_to_string(cfg).unwrap();
        text.push_str("[zenoh]\nmode = \"client\"\nlisten = []\n");
        std::fs::write(cfg, text).unwrap();
    }
    let mut a = client(&a_cfg, a_bus.prefix());
    let mut b = client(&b_cfg, b_bus.prefix());
    let a_est = a_bus.publish(a_bus.names().estimate());
    let b_est = b_bus.publish(b_bus.names().estimate());
    let a_peers = a_bus.subscribe(a_bus.names().fleet_peer());
    let mut got = Vec::new();
    let end = Deadline::after(Duration::from_secs(20));
    while router.is_running() {
        assert!(!end.passed(), "the router never finished:\n{}", router.stderr_text());
        a_est.send(estimate(7)).unwrap();
        b_est.send(estimate(9)).unwrap();
        while let Ok(Some(p)) = a_peers.receive() {
            got.push(p);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // Through the router, as clients: robot 1 placed robot 2 as over a peer-to-peer link.
    let p = got.last().unwrap_or_else(|| panic!("nothing through the router:\n{}", a.stderr_text()));
    assert_eq!(p.robot_id, 2);
    assert!((p.x_m - 1.0).abs() < 1e-5 && (p.y_m + 1.0).abs() < 1e-5, "({}, {})", p.x_m, p.y_m);
    assert!(got.len() >= 20, "{} records", got.len());
    // The router's own decoder, from the documented layout, read both robots' messages.
    let out = router.stdout_text();
    let rows: Vec<&str> = out.lines().filter(|l| l.starts_with('{')).collect();
    assert_eq!(rows.len(), 2, "{out}");
    for (row, (id, y)) in rows.iter().zip([(1, -0.5), (2, 0.5)]) {
        let field = |name: &str| -> f64 {
            let at = row.find(&format!("\"{name}\": ")).unwrap_or_else(|| panic!("{name} in {row}"));
            let rest = &row[at + name.len() + 4..];
            rest[..rest.find([',', '}']).unwrap()].trim().parse().unwrap()
        };
        assert!(row.contains(&format!("\"key\": \"lightseek/fleet/v1/{id}/state\"")), "{row}");
        assert_eq!(
            (field("version"), field("robot"), field("reserved"), field("bad")),
            (1.0, f64::from(id), 0.0, 0.0),
            "{row}"
        );
        assert!(field("messages") >= 20.0, "{row}");
        // 1 m ahead of a start at (3, y) facing -x: (2, y); light 150; gradient along -x.
        assert!((field("x") - 2.0).abs() < 1e-5 && (field("y") - y).abs() < 1e-5, "{row}");
        assert!((field("light") - 150.0).abs() < 1e-3 && (field("grad_x") + 0.8).abs() < 1e-5, "{row}");
        assert_eq!(field("flags"), 12.0, "POSITION_VALID | ESTIMATE_VALID: {row}");
        assert!(field("age_ms") < 1000.0, "{row}");
    }
    for p in [&mut a, &mut b] {
        p.terminate();
        assert_eq!(p.wait_timeout(Duration::from_secs(10)).and_then(|s| s.code()), Some(0), "{}", p.stderr_text());
    }
}

#[test]
fn a_hung_peer_stalls_neither_the_others_nor_the_link() {
    // Three links; robot 3's is stopped (SIGSTOP: its TCP connections stay up, nothing flows,
    // what is sent to it piles up in the kernel) for 3 s. Robots 1 and 2 go on hearing each
    // other at the full rate meanwhile, and hear robot 3 again once it runs.
    let dir = temp_dir("fleet-link-hung");
    let buses = [TestBus::new("fl-h1"), TestBus::new("fl-h2"), TestBus::new("fl-h3")];
    let ports = [free_tcp_port(), free_tcp_port(), free_tcp_port()];
    let cfgs: Vec<_> =
        (0..3u16).map(|i| config(dir.path(), &format!("h{i}"), i + 1, 3.0, 0.5 * f64::from(i) - 0.5, 180.0)).collect();
    let est: Vec<_> = buses.iter().map(|b| b.publish(b.names().estimate())).collect();
    let peers: Vec<_> = buses.iter().map(|b| b.subscribe(b.names().fleet_peer())).collect();
    let mut links: Vec<TestProcess> = (0..3)
        .map(|i| {
            let connect = if i == 0 { None } else { Some(ports[0]) };
            link(&cfgs[i], buses[i].prefix(), ports[i], connect)
        })
        .collect();
    // counts[receiver][sender], over a window.
    let window = |secs: f64| -> [[u32; 3]; 3] {
        let mut counts = [[0u32; 3]; 3];
        let end = std::time::Instant::now() + Duration::from_secs_f64(secs);
        while std::time::Instant::now() < end {
            for e in &est {
                e.send(estimate(3)).unwrap();
            }
            for (i, sub) in peers.iter().enumerate() {
                while let Ok(Some(p)) = sub.receive() {
                    counts[i][p.robot_id as usize - 1] += 1;
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        counts
    };
    let end = Deadline::after(Duration::from_secs(20));
    loop {
        let c = window(1.0);
        if (0..3).all(|i| (0..3).all(|k| i == k || c[i][k] >= 5)) {
            break;
        }
        assert!(!end.passed(), "the three links never all heard each other: {c:?}");
    }
    links[2].signal(rustix::process::Signal::STOP.as_raw());
    let hung = window(3.0);
    links[2].signal(rustix::process::Signal::CONT.as_raw());
    let after = window(3.0);
    eprintln!("records [receiver][sender] while robot 3 hung (3 s): {hung:?}; after (3 s): {after:?}");
    assert!(hung[0][1] >= 24 && hung[1][0] >= 24, "1 and 2 slowed by a hung 3: {hung:?}");
    assert!(hung[0][2] <= 3 && hung[1][2] <= 3, "a hung link sent: {hung:?}");
    assert!(after[0][2] >= 20 && after[1][2] >= 20 && after[2][0] >= 20, "3 not back: {after:?}");
    for (i, l) in links.iter_mut().enumerate() {
        l.terminate();
        assert_eq!(
            l.wait_timeout(Duration::from_secs(10)).and_then(|s| s.code()),
            Some(0),
            "link {}: {}",
            i + 1,
            l.stderr_text()
        );
    }
}
