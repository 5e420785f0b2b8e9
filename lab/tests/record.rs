//! Record, watch, replay (issue 13) end to end:
//! - a demo's MCAP opened by an independent reader (the `mcap` crate, not the Foxglove SDK
//!   that wrote it): every channel with its schema, counts consistent with the rates;
//! - a live WebSocket client subscribing during that demo and decoding telemetry;
//! - `lightseek replay` of the demo's recording: every command bit for bit; open loop with
//!   another design; `lightseek-lab plot` draws the figures;
//! - bad input: truncated, corrupt, foreign, not MCAP, another bus layout: a clear error
//!   naming the file, never a panic;
//! - a stalled (SIGSTOPped) recorder does not slow the daemon;
//! - a SIGKILLed recorder's file is repaired by the next recorder and `lightseek recover`,
//!   then opens with the official Python reader's default calls;
//! - a busy live port is a warning, and the view comes up once the port frees.
//!
//! The demo and plot are the lab's (`lightseek-lab`), record, replay and recover the ops tool's
//! (`lightseek`): both binaries must be built (`cargo build --bins`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lightseek_bus::{EscTelemetry, ProcessKind};
use lightseek_record::json::Recorded;
use lightseek_record::topics;
use lightseek_testkit::net::free_tcp_port;
use lightseek_testkit::process::{Output, Spawn};

/// What the independent reader found per topic: schema name, schema encoding, count.
fn channels(path: &Path) -> BTreeMap<String, (String, String, usize)> {
    let bytes = std::fs::read(path).unwrap();
    let mut out: BTreeMap<String, (String, String, usize)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let (name, enc) =
            m.channel.schema.as_ref().map_or((String::new(), String::new()), |s| (s.name.clone(), s.encoding.clone()));
        out.entry(m.channel.topic.clone()).or_insert((name, enc, 0)).2 += 1;
    }
    out
}

/// Connects to the live view (retrying while the demo starts), subscribes to the raw
/// telemetry and returns the first `n` telemetry records it decodes.
fn live_telemetry(port: u16, n: usize, timeout: Duration) -> Vec<EscTelemetry> {
    use tungstenite::Message;
    use tungstenite::client::IntoClientRequest;
    let deadline = Instant::now() + timeout;
    let mut ws = loop {
        let mut req = format!("ws://127.0.0.1:{port}").into_client_request().unwrap();
        req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        match tungstenite::connect(req) {
            Ok((ws, _)) => break ws,
            Err(e) => {
                assert!(Instant::now() < deadline, "live view on port {port} never answered: {e}");
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    };
    let mut subscribed = false;
    let mut got = Vec::new();
    while got.len() < n {
        assert!(Instant::now() < deadline, "only {} telemetry records within {timeout:?}", got.len());
        match ws.read().unwrap() {
            Message::Text(t) if !subscribed => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if v["op"] == "advertise" {
                    let id = v["channels"].as_array().unwrap().iter().find(|c| c["topic"] == topics::TELEMETRY);
                    if let Some(c) = id {
                        assert_eq!(c["encoding"], "json");
                        assert_eq!(c["schemaName"], "lightseek::EscTelemetry");
                        let sub = serde_json::json!({
                            "op": "subscribe",
                            "subscriptions": [{ "id": 7, "channelId": c["id"] }],
                        });
                        ws.send(Message::text(sub.to_string())).unwrap();
                        subscribed = true;
                    }
                }
            }
            // opcode 1 (message data), subscription id (u32 LE), log time (u64 LE), payload.
            Message::Binary(b)
                if subscribed && b.first() == Some(&1) && b.len() > 13 && b[1..5] == 7u32.to_le_bytes() =>
            {
                got.push(EscTelemetry::decode(&b[13..]).unwrap());
            }
            _ => {}
        }
    }
    got
}

/// Runs `bin` (`lightseek`, the ops tool, or `lightseek-lab`) to its end, output buffered.
fn run(bin: &str, args: &[&str]) -> lightseek_testkit::process::Finished {
    Spawn::bin(bin).args(args).stdout(Output::Buffer).stderr(Output::Buffer).run(Duration::from_secs(300))
}

fn lightseek(args: &[&str]) -> lightseek_testkit::process::Finished {
    run("lightseek", args)
}

#[test]
fn a_demo_records_serves_live_and_replays_bit_for_bit() {
    let dir = lightseek_testkit::temp_dir("lightseek-record-demo");
    let out = dir.path().join("demo");
    let port = free_tcp_port();
    let demo = Spawn::bin("lightseek-lab")
        .args(["demo", "--duration", "12", "--live", "--live-port", &port.to_string(), "--out"])
        .arg(&out)
        .stdout(Output::Buffer)
        .stderr(Output::Buffer)
        .spawn();
    let live = live_telemetry(port, 20, Duration::from_secs(120));
    assert!(live.windows(2).all(|w| w[1].tick > w[0].tick), "live ticks in order");
    let finished = demo.finish(Duration::from_secs(300));
    assert!(finished.status.success(), "{}\n{}", finished.stdout, finished.stderr);

    let files: Vec<PathBuf> = std::fs::read_dir(out.join("recording")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let file = &files[0];
    let ch = channels(file);
    for (topic, schema) in [
        (topics::LIGHT, "lightseek::LightSample"),
        (topics::WHEEL_CMD, "lightseek::WheelCommand"),
        (topics::WHEEL_STATE, "lightseek::WheelState"),
        (topics::TELEMETRY, "lightseek::EscTelemetry"),
        (topics::GROUND_TRUTH, "lightseek::GroundTruth"),
    ] {
        let (name, enc, n) = ch.get(topic).unwrap_or_else(|| panic!("{topic} missing: {ch:?}"));
        assert_eq!((name.as_str(), enc.as_str()), (schema, "jsonschema"), "{topic}");
        assert!(*n > 0, "{topic}");
    }
    for kind in ProcessKind::ALL {
        let (name, _, n) = &ch[&topics::health(kind)];
        assert_eq!(name, "lightseek::Health");
        assert!(*n >= 3, "{kind:?}: {n} health records in a 12 s demo (1 Hz)");
        assert!(ch.contains_key(&topics::plot_health(kind)));
    }
    for (topic, schema) in [
        (topics::ODOM_POSE, "foxglove.PoseInFrame"),
        (topics::ODOM_PATH, "foxglove.PosesInFrame"),
        (topics::TRUTH_POSE, "foxglove.PoseInFrame"),
        (topics::TRUTH_PATH, "foxglove.PosesInFrame"),
        (topics::LAMP, "foxglove.SceneUpdate"),
        (topics::TF, "foxglove.FrameTransforms"),
    ] {
        let (name, enc, _) = ch.get(topic).unwrap_or_else(|| panic!("{topic} missing: {ch:?}"));
        assert_eq!((name.as_str(), enc.as_str()), (schema, "protobuf"), "{topic}");
    }

    // Counts against the rates: the daemon ticks at 100 Hz, the world publishes truth at 100 Hz.
    let rec = lightseek_record::open(file).unwrap();
    assert!(rec.truncated.is_none(), "{:?}", rec.truncated);
    let t = &rec.telemetry;
    let span_s = (t.last().unwrap().t_tick_ns - t.first().unwrap().t_tick_ns) as f64 * 1e-9;
    assert!(span_s > 5.0, "telemetry spans {span_s} s");
    let ticks = t.last().unwrap().tick - t.first().unwrap().tick + 1;
    assert_eq!(t.len() as u64, ticks, "a telemetry record per tick, none lost");
    // The daemon's rate as it ran: 100 Hz less the periods it counted as missed (a loaded
    // machine overruns; that is the daemon's to report, and the recorder must show it).
    let overruns = t.last().unwrap().overruns - t.first().unwrap().overruns;
    let expected = span_s * 100.0 - overruns as f64;
    let intervals = (t.len() - 1) as f64;
    assert!(
        (intervals - expected).abs() <= 0.02 * span_s * 100.0 + 3.0,
        "{intervals} telemetry intervals in {span_s} s with {overruns} overruns (expected {expected})"
    );
    let handed: u64 = t.iter().map(|x| u64::from(x.light_count)).sum();
    assert!(rec.light.len() as u64 >= handed, "{} samples recorded, {handed} handed to ticks", rec.light.len());
    assert!(rec.wheel_cmd.len() as f64 >= 0.95 * t.len() as f64, "{} commands, {} ticks", rec.wheel_cmd.len(), t.len());
    assert_eq!(ch[topics::ODOM_POSE].2, rec.wheel_state.len(), "a pose per wheel state");
    assert_eq!(ch[topics::PLOT_ESC].2, t.len(), "an ESC view per tick");
    let g = &rec.ground_truth;
    let g_rate = (g.len() - 1) as f64 / ((g.last().unwrap().t_ns - g.first().unwrap().t_ns) as f64 * 1e-9);
    assert!((80.0..=120.0).contains(&g_rate), "ground truth at {g_rate} Hz");

    let file_s = file.to_str().unwrap();
    let r = lightseek(&["replay", file_s]);
    assert!(r.status.success(), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("reproduced bit for bit"), "{}", r.stdout);

    let csv = dir.path().join("classic.csv");
    let r = lightseek(&["replay", file_s, "--design", "classic", "--out", csv.to_str().unwrap()]);
    assert!(r.status.success(), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.starts_with("OPEN LOOP"), "{}", r.stdout);
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, t.len() + 1, "a comparison row per tick");

    let plots = dir.path().join("plots");
    let r = run("lightseek-lab", &["plot", file_s, "--out", plots.to_str().unwrap()]);
    assert!(r.status.success(), "{}\n{}", r.stdout, r.stderr);
    for f in ["path.png", "x.png", "a_x.png", "j_x.png"] {
        assert!(plots.join(f).metadata().unwrap().len() > 1000, "{f}");
    }

    // Interrupted: the first 60 % of the file (no footer) still replays up to its last chunk.
    let bytes = std::fs::read(file).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let r = lightseek(&["replay", cut.to_str().unwrap()]);
    assert!(r.status.success(), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stderr.contains("cut.mcap") && r.stderr.contains("chunk"), "{}", r.stderr);
}

#[test]
fn a_busy_live_port_is_a_warning_and_the_view_comes_up_when_it_frees() {
    let dir = lightseek_testkit::temp_dir("lightseek-record-busy-port");
    let busy = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = busy.local_addr().unwrap().port();
    let names = lightseek_bus::ServiceNames::unique("lightseek-test-busy").unwrap();
    let log = dir.path().join("record.log");
    let mut recorder = Spawn::bin("lightseek")
        .args(["record", "--live-port", &port.to_string(), "--prefix", names.prefix(), "--dir"])
        .arg(dir.path().join("rec"))
        .stderr(Output::File(log.clone()))
        .spawn();
    let read_log = || std::fs::read_to_string(&log).unwrap_or_default();
    let deadline = Instant::now() + Duration::from_secs(30);
    while !read_log().contains("live view not serving") {
        assert!(Instant::now() < deadline, "no warning: {}", read_log());
        assert!(recorder.wait_timeout(Duration::from_millis(100)).is_none(), "the recorder exited: {}", read_log());
    }
    // Recording goes on: its file is there and the recorder keeps running.
    std::thread::sleep(Duration::from_secs(1));
    assert!(recorder.wait_timeout(Duration::from_millis(10)).is_none(), "the recorder exited: {}", read_log());
    assert_eq!(std::fs::read_dir(dir.path().join("rec")).unwrap().count(), 1);
    // The port frees: the view comes up at the next try (every 10 s), for the old protocol name too.
    drop(busy);
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        let mut req =
            tungstenite::client::IntoClientRequest::into_client_request(format!("ws://127.0.0.1:{port}")).unwrap();
        req.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.websocket.v1".parse().unwrap());
        match tungstenite::connect(req) {
            Ok((mut ws, resp)) => {
                assert_eq!(resp.headers()["sec-websocket-protocol"], "foxglove.websocket.v1");
                ws.close(None).ok();
                break;
            }
            Err(e) => assert!(Instant::now() < deadline, "the live view never came up: {e}\n{}", read_log()),
        }
        std::thread::sleep(Duration::from_millis(250));
    }
    recorder.terminate();
    let status = recorder.wait_timeout(Duration::from_secs(20)).expect("exits on SIGTERM");
    assert!(status.success(), "{}", read_log());
    assert!(read_log().contains("live view serving (its port was busy)"), "{}", read_log());
}

/// Writes an MCAP with the mcap crate: a `lightseek` metadata record if given, one message.
fn write_mcap(path: &Path, metadata: Option<BTreeMap<String, String>>, topic: &str) {
    let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(path).unwrap())).unwrap();
    if let Some(m) = metadata {
        w.write_metadata(&mcap::records::Metadata { name: "lightseek".into(), metadata: m }).unwrap();
    }
    let schema = w.add_schema("std_msgs/String", "ros2msg", b"string data").unwrap();
    let channel = w.add_channel(schema, topic, "cdr", &BTreeMap::new()).unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader { channel_id: channel, sequence: 1, log_time: 1, publish_time: 1 },
        b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00",
    )
    .unwrap();
    w.finish().unwrap();
}

#[test]
fn bad_recordings_are_refused_naming_the_file_and_the_problem() {
    let dir = lightseek_testkit::temp_dir("lightseek-record-bad");
    let p = |name: &str| dir.path().join(name);

    std::fs::write(p("notes.mcap"), "hello, not a recording\n").unwrap();
    let mut garbage = b"\x89MCAP0\r\n".to_vec();
    garbage.extend((0..4000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8));
    std::fs::write(p("garbage.mcap"), &garbage).unwrap();
    write_mcap(&p("rosbag.mcap"), None, "/chatter");
    let old: BTreeMap<String, String> = [
        ("bus_layout".to_owned(), "0123456789abcdef".to_owned()),
        ("bus_sizes".to_owned(), "EscTelemetry=152".to_owned()),
    ]
    .into();
    write_mcap(&p("old.mcap"), Some(old), topics::TELEMETRY);

    let expected_layout = lightseek_record::json::layout_fingerprint();
    for (file, needles) in [
        ("notes.mcap", vec!["not an MCAP file"]),
        ("garbage.mcap", vec!["corrupt MCAP"]),
        ("rosbag.mcap", vec!["not a lightseek recording", "/chatter"]),
        ("old.mcap", vec!["bus layout 0123456789abcdef", "EscTelemetry=152", &expected_layout, "EscTelemetry=192"]),
        ("missing.mcap", vec!["No such file"]),
    ] {
        for (bin, cmd) in [("lightseek", "replay"), ("lightseek-lab", "plot")] {
            let r = run(bin, &[cmd, p(file).to_str().unwrap()]);
            assert_eq!(r.code(), Some(2), "{cmd} {file}: {}\n{}", r.stdout, r.stderr);
            assert!(r.stderr.contains(file), "{cmd} {file}: {}", r.stderr);
            for n in &needles {
                assert!(r.stderr.contains(n), "{cmd} {file}: no {n:?} in {}", r.stderr);
            }
            assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
        }
    }
}

#[test]
fn a_stalled_recorder_does_not_slow_the_daemon() {
    use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
    use lightseek_bus::{ServiceNames, TopicSubscriber, create_node};
    use lightseek_lab_stack::stack::{Scheduling, Stack, StackOptions};

    let dir = lightseek_testkit::temp_dir("lightseek-record-stall");
    let names = ServiceNames::unique("lightseek-test-stall").unwrap();
    let node = create_node("stall-test", SignalHandlingMode::Disabled).unwrap();
    let telemetry = TopicSubscriber::open(&node, names.telemetry()).unwrap();
    let cfg = tb3_stack(dir.path(), names.prefix(), 3);
    let mut recorder = Spawn::bin("lightseek")
        .args([
            "record",
            "--no-live",
            "--daemon-config",
            "/nonexistent/lightseekd.toml",
            "--prefix",
            names.prefix(),
            "--dir",
        ])
        .arg(dir.path().join("rec"))
        .stderr(Output::File(dir.path().join("record.log")))
        .spawn();
    // As deployed (SCHED_FIFO where the OS permits): on a loaded machine the normal scheduler
    // gives the daemon overruns that differ window to window whatever the recorder does.
    let mut stack =
        Stack::start_with(cfg, StackOptions { scheduling: Scheduling::AsDeployed, ..StackOptions::default() }).unwrap();
    // Ticks and overruns the daemon reports over `window` (drained every 50 ms: the buffer
    // holds 64 records, 640 ms at 100 Hz).
    let window = |d: Duration| {
        let end = Instant::now() + d;
        let (mut n, mut first, mut last) = (0u64, None, None);
        while Instant::now() < end {
            std::thread::sleep(Duration::from_millis(50));
            while let Some(t) = telemetry.receive().unwrap() {
                n += 1;
                first.get_or_insert(t);
                last = Some(t);
            }
        }
        let (first, last) = (first.expect("telemetry"), last.expect("telemetry"));
        (n, last.tick - first.tick + 1, last.overruns - first.overruns)
    };
    window(Duration::from_secs(4)); // start-up
    let (n_a, ticks_a, over_a) = window(Duration::from_secs(5));
    recorder.signal(libc::SIGSTOP);
    let (n_b, ticks_b, over_b) = window(Duration::from_secs(5));
    recorder.signal(libc::SIGCONT);
    stack.stop();
    recorder.terminate();
    let status = recorder.wait_timeout(Duration::from_secs(20)).expect("recorder exits on SIGTERM");
    assert!(status.success(), "{}", std::fs::read_to_string(dir.path().join("record.log")).unwrap_or_default());
    println!("recording: {n_a} records / {ticks_a} ticks, {over_a} overruns; stalled: {n_b} / {ticks_b}, {over_b}");
    // 100 Hz either way: the stalled subscriber costs the publisher nothing.
    assert!(
        (ticks_b + over_b) as f64 >= 0.9 * 500.0 && n_b == ticks_b,
        "stalled: {n_b} records, {ticks_b} ticks, {over_b} overruns"
    );
    match stack.fifo_refused() {
        None => assert!(over_b <= over_a + 5, "overruns {over_a} -> {over_b} while the recorder was stalled"),
        Some(why) => println!("SCHED_FIFO refused ({why}): overruns not compared"),
    }
    // The recorder lost what overflowed its buffers while stopped, and its file still opens.
    let files: Vec<PathBuf> = std::fs::read_dir(dir.path().join("rec")).unwrap().map(|e| e.unwrap().path()).collect();
    let rec = lightseek_record::open(&files[0]).unwrap();
    let gap = rec.telemetry.windows(2).map(|w| w[1].seq - w[0].seq).max().unwrap_or(0);
    assert!(gap > 64, "the stall shows as a gap of {gap} telemetry records in the recording");
}

/// What the `mcap` crate (not the writing SDK) reads from a file that may have no footer:
/// per topic the count and the first and last log time, and whether the stream ended in an
/// error (the chunk being written when the recorder died).
fn read_until_error(path: &Path) -> (BTreeMap<String, (usize, u64, u64)>, bool) {
    let bytes = std::fs::read(path).unwrap();
    let mut out: BTreeMap<String, (usize, u64, u64)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let Ok(m) = m else { return (out, true) };
        let e = out.entry(m.channel.topic.clone()).or_insert((0, m.log_time, m.log_time));
        (e.0, e.1, e.2) = (e.0 + 1, e.1.min(m.log_time), e.2.max(m.log_time));
    }
    (out, false)
}

#[test]
fn a_killed_recorder_leaves_a_readable_file_and_replay_crosses_a_dead_sensor() {
    use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
    use lightseek_bus::{ServiceNames, TelemetryFlags, TopicSubscriber, create_node};
    use lightseek_lab_stack::stack::{Proc, Stack};
    use lightseek_runtime::clock::monotonic_ns;

    let dir = lightseek_testkit::temp_dir("lightseek-record-kill9");
    let rec_dir = dir.path().join("rec");
    let names = ServiceNames::unique("lightseek-test-kill9").unwrap();
    let node = create_node("kill9-test", SignalHandlingMode::Disabled).unwrap();
    let telemetry = TopicSubscriber::open(&node, names.telemetry()).unwrap();
    // The daemon's config as the stack starts it (`--preset tb3`), stored in the recording.
    let daemon_toml = dir.path().join("lightseekd.toml");
    std::fs::write(&daemon_toml, "preset = \"tb3\"\n").unwrap();
    let mut recorder = Spawn::bin("lightseek")
        .args(["record", "--no-live", "--prefix", names.prefix(), "--daemon-config"])
        .arg(&daemon_toml)
        .arg("--dir")
        .arg(&rec_dir)
        .stderr(Output::File(dir.path().join("record.log")))
        .spawn();
    // The recorder subscribes before it creates its file: with the file there, the daemon's
    // first tick is recorded (replay needs the run from its start).
    let deadline = Instant::now() + Duration::from_secs(20);
    let file = loop {
        if let Some(e) = std::fs::read_dir(&rec_dir).ok().and_then(|mut d| d.next()) {
            break e.unwrap().path();
        }
        assert!(Instant::now() < deadline, "the recorder never created its file");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stack = Stack::start(tb3_stack(dir.path(), names.prefix(), 5)).unwrap();
    // Telemetry over `d`, or until `enough` holds; every record's t_ns kept.
    let mut seen_ns: Vec<u64> = Vec::new();
    let mut window = |d: Duration, enough: &dyn Fn(&Seen) -> bool| {
        let end = Instant::now() + d;
        let mut seen = Seen::default();
        while Instant::now() < end && !enough(&seen) {
            std::thread::sleep(Duration::from_millis(50));
            while let Some(t) = telemetry.receive().unwrap() {
                seen.add(t.flags);
                seen_ns.push(t.t_ns);
            }
        }
        seen
    };
    let daemon_log_path = stack.config().log(Proc::Daemon);
    let daemon_log = || std::fs::read_to_string(&daemon_log_path).unwrap_or_default();
    window(Duration::from_secs(3), &|_| false);
    // The daemon seeks on fresh light (it has learnt the sensor's rhythm) before the kill: a
    // stack slow to start on a loaded machine must not turn into a missed death.
    let fresh = window(Duration::from_secs(20), &|s| s.fresh_run >= 100);
    assert!(fresh.fresh_run >= 100, "the daemon never ran 1 s on fresh light: {fresh:?}\n{}", daemon_log());
    // The sensor-driver dies: the daemon zeroes from its dead-node event on (LIGHT_GONE).
    stack.kill(Proc::SensorDriver, libc::SIGKILL);
    let dead = window(Duration::from_secs(1), &|_| false);
    assert!(dead.gone > 10, "within 1 s of the sensor-driver's death: {dead:?}\n{}", daemon_log());
    stack.restart(Proc::SensorDriver).unwrap();
    window(Duration::from_secs(2), &|_| false);
    recorder.signal(libc::SIGKILL);
    let killed_ns = monotonic_ns();
    let status = recorder.wait_timeout(Duration::from_secs(5)).expect("a killed recorder is reaped");
    assert_eq!(std::os::unix::process::ExitStatusExt::signal(&status), Some(libc::SIGKILL));
    // The stack keeps running without its recorder.
    let after = window(Duration::from_secs(1), &|_| false);
    assert!(after.n >= 40 && after.gone == 0, "in the second after the kill: {after:?}");
    assert!(stack.exited().is_empty(), "a stack process exited");
    stack.stop();

    // The independent reader: every message up to the last complete chunk, then the torn one.
    // Log times are Unix-epoch: back to the monotonic clock with the file's offset.
    let offset_ns: i128 = lightseek_record::open(&file).unwrap().metadata["clock_offset_ns"].parse().unwrap();
    let (topics_read, torn) = read_until_error(&file);
    let (n, first_log, last_log) = topics_read[topics::TELEMETRY];
    assert!(first_log > 1_700_000_000_000_000_000, "log time {first_log} is a date");
    let (first_ns, last_ns) = ((i128::from(first_log) - offset_ns) as u64, (i128::from(last_log) - offset_ns) as u64);
    let span_s = (last_ns - first_ns) as f64 * 1e-9;
    let rate_hz = (n - 1) as f64 / span_s;
    println!(
        "kill -9: {n} telemetry records over {span_s:.2} s ({rate_hz:.1} Hz), the last {:.0} ms before the kill; \
         footer missing: {torn}",
        (killed_ns.saturating_sub(last_ns)) as f64 * 1e-6
    );
    assert!(span_s > 4.0, "telemetry spans {span_s} s of the ~6 s recorded");
    // Chunks close every second: at most that (and a poll) is lost.
    assert!(
        killed_ns - last_ns < 1_500_000_000,
        "the last record is {} ms before the kill",
        (killed_ns - last_ns) / 1_000_000
    );
    for topic in [topics::LIGHT, topics::WHEEL_CMD, topics::WHEEL_STATE, topics::GROUND_TRUTH, topics::ODOM_POSE] {
        assert!(topics_read.get(topic).is_some_and(|c| c.0 > 50), "{topic}: {:?}", topics_read.get(topic));
    }
    // Our reader agrees. Consistent with the time recorded: as many records as this test's
    // own subscriber saw published between the first and the last recorded one (the daemon's
    // rate on this machine, whatever it was), and the publisher's seq has no gap.
    let rec = lightseek_record::open(&file).unwrap();
    assert_eq!(rec.telemetry.len(), n);
    let (first, last) = (rec.telemetry[0], *rec.telemetry.last().unwrap());
    assert_eq!(last.seq - first.seq + 1, n as u64, "a record per tick run, none lost");
    let seen = seen_ns.iter().filter(|t| (first.t_ns..=last.t_ns).contains(t)).count();
    assert!(seen.abs_diff(n) <= n / 100 + 1, "{n} recorded, {seen} published in that time");
    assert!(rate_hz > 40.0, "the daemon ran {rate_hz} ticks/s");
    let flagged = rec.telemetry.iter().filter(|t| t.flags.contains(TelemetryFlags::LIGHT_GONE)).count();
    assert!(flagged > 10, "{flagged} LIGHT_GONE ticks recorded");

    // Replay across the dead sensor: the zeroing comes back from the flag, bit for bit.
    let r = lightseek(&["replay", file.to_str().unwrap()]);
    assert!(r.status.success(), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stdout.contains("reproduced bit for bit"), "{}\n{}", r.stdout, r.stderr);

    // The next recorder repairs the torn file when it starts (a copy goes to `lightseek recover`).
    let copy = dir.path().join("torn-copy.mcap");
    std::fs::copy(&file, &copy).unwrap();
    let python = python_mcap();
    if python {
        let e = python_read(&file).expect_err("a torn file does not open with Python's default calls");
        println!("before the repair, Python mcap: {e}");
    }
    let mut next = Spawn::bin("lightseek")
        .args(["record", "--no-live", "--prefix", names.prefix(), "--dir"])
        .arg(&rec_dir)
        .stderr(Output::File(dir.path().join("record2.log")))
        .spawn();
    let deadline = Instant::now() + Duration::from_secs(30);
    while !lightseek_record::recover::is_complete(&file).unwrap() {
        assert!(Instant::now() < deadline, "the next recorder did not repair {file:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
    next.terminate();
    let log2 = std::fs::read_to_string(dir.path().join("record2.log")).unwrap_or_default();
    assert!(next.wait_timeout(Duration::from_secs(20)).expect("exits on SIGTERM").success(), "{log2}");
    assert!(log2.contains("repaired a torn recording"), "{log2}");
    let repaired = lightseek_record::open(&file).unwrap();
    assert_eq!(repaired.telemetry.len(), n, "every telemetry record kept");
    let r = lightseek(&["replay", file.to_str().unwrap()]);
    assert!(r.status.success() && r.stdout.contains("reproduced bit for bit"), "{}\n{}", r.stdout, r.stderr);
    assert!(r.stderr.contains("repaired after its recorder died"), "{}", r.stderr);
    let r = lightseek(&["recover", copy.to_str().unwrap()]);
    assert!(r.status.success() && r.stdout.contains("repaired"), "{}\n{}", r.stdout, r.stderr);
    println!("{}", r.stdout.trim());
    if python {
        for f in [&file, &copy] {
            let v = python_read(f).unwrap_or_else(|e| panic!("{f:?} after the repair, Python mcap: {e}"));
            println!("after the repair, Python mcap on {}: {v}", f.display());
            assert_eq!(v["topics"][topics::TELEMETRY].as_u64(), Some(n as u64));
            assert_eq!(v["summary_message_count"], v["messages"]);
        }
    }
}

/// Whether python3 with mcap 1.6 is here (`scripts/setup.sh` installs it); says why not.
fn python_mcap() -> bool {
    let probe = std::process::Command::new("python3")
        .args(["-c", "import importlib.metadata as m, mcap.reader; print(m.version('mcap'))"])
        .output();
    let ok = probe.as_ref().is_ok_and(|o| o.status.success() && o.stdout.starts_with(b"1.6."));
    if !ok {
        println!("SKIPPED the Python reader checks: no python3 with mcap 1.6 (`pip install 'mcap==1.6.*'`): {probe:?}");
    }
    ok
}

/// The official Python reader's default calls (crates/record/tests/python/read_mcap.py).
fn python_read(file: &Path) -> Result<serde_json::Value, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/record/tests/python/read_mcap.py");
    let o = std::process::Command::new("python3").arg(script).arg(file).output().unwrap();
    if o.status.success() {
        Ok(serde_json::from_slice(&o.stdout).unwrap())
    } else {
        Err(String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("").to_owned())
    }
}

/// Telemetry records seen: how many, how many flagged LIGHT_GONE and STALE_INPUT, and how
/// many in a row up to the newest were not stale.
#[derive(Debug, Default)]
struct Seen {
    n: u64,
    gone: u64,
    stale: u64,
    fresh_run: u64,
}

impl Seen {
    fn add(&mut self, flags: lightseek_bus::TelemetryFlags) {
        let stale = flags.contains(lightseek_bus::TelemetryFlags::STALE_INPUT);
        self.n += 1;
        self.gone += u64::from(flags.contains(lightseek_bus::TelemetryFlags::LIGHT_GONE));
        self.stale += u64::from(stale);
        self.fresh_run = if stale { 0 } else { self.fresh_run + 1 };
    }
}

/// The tb3 stack through the OpenCR under `prefix`, its logs in `dir/logs`.
fn tb3_stack(dir: &Path, prefix: &str, seed: u64) -> lightseek_lab_stack::stack::StackConfig {
    lightseek_lab_stack::stack::StackConfig {
        bin_dir: lightseek_testkit::process::bin_dir(),
        run_dir: dir.join("logs"),
        prefix: prefix.to_owned(),
        motor: lightseek_tb3::MotorKind::Opencr,
        preset: "tb3".into(),
        design: None,
        seed: Some(seed),
        start_heading_rad: None,
        faults: None,
        log_level: "info".into(),
        timing: false,
    }
}
