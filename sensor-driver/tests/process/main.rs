//! The real `sensor-driver` binary against a pty "sensor board" and the real bus.

mod common;

use std::time::Duration;

use common::{Bus, Rig, boot_line, error_line, fast_config, frame, port_link, run_to_exit, sample_line, spawn_driver};
use lightseek_bus::payload::counters::sensor_driver as slot;
use lightseek_bus::payload::fault;
use lightseek_bus::{HealthState, LightFlags};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_testkit::pty::Pty;
use lightseek_testkit::{Deadline, OrPanic, ok};

fn seqs_and_flags(samples: &[lightseek_bus::LightSample]) -> Vec<(u32, LightFlags)> {
    samples.iter().map(|s| (s.device_seq, s.flags)).collect()
}

#[test]
fn good_lines_at_100_hz_arrive_in_order_with_their_fields() {
    let mut rig = Rig::start();
    let t_start_ns = monotonic_ns();
    let mut written_ns = Vec::new();
    let mut samples = Vec::new();
    for i in 0..100u32 {
        written_ns.push(monotonic_ns());
        rig.write(&sample_line(i, 1_000 + 10 * i, f64::from(i) * 1.25));
        std::thread::sleep(Duration::from_millis(10));
        // Keep up, as a real subscriber would: the light buffer holds 32 samples. Should the
        // driver be starved of CPU, wait for it rather than let a burst overflow the buffer.
        rig.bus.drain(&mut samples);
        let written = usize::try_from(i).unwrap_or(0) + 1;
        if written - samples.len().min(written) >= 16 {
            samples.extend(rig.bus.samples(written - 8 - samples.len(), Duration::from_secs(10)));
        }
    }
    samples.extend(rig.bus.samples(100_usize.saturating_sub(samples.len()), Duration::from_secs(10)));
    let t_end_ns = monotonic_ns();
    assert_eq!(samples.len(), 100);
    for (i, s) in samples.iter().enumerate() {
        let n = u32::try_from(i).unwrap_or(u32::MAX);
        assert_eq!((s.device_seq, s.device_ms, s.value), (n, 1_000 + 10 * n, f64::from(n) * 1.25));
        assert_eq!(s.seq, u64::try_from(i).unwrap_or(0) + 1, "bus seq");
        // A line cannot be read before it was written, nor after the test received it.
        assert!(s.t_read_ns >= written_ns[i] && s.t_read_ns <= t_end_ns, "t_read_ns of {i}");
        let expected = if i == 0 { LightFlags::FIRST_AFTER_RESET } else { LightFlags::NONE };
        assert_eq!(s.flags, expected, "flags of {i}");
        assert_eq!(s._pad, 0);
    }
    assert!(samples.windows(2).all(|w| w[0].t_read_ns <= w[1].t_read_ns));
    assert!(samples[0].t_read_ns >= t_start_ns);
    assert!(rig.driver.status().is_none());
}

#[test]
fn bad_input_is_dropped_and_the_next_good_line_is_published() {
    let mut rig = Rig::start();
    let mut bad_checksum = sample_line(2, 20, 2.0);
    let star = bad_checksum.iter().position(|b| *b == b'*').unwrap_or(0);
    bad_checksum[star + 1] = if bad_checksum[star + 1] == b'0' { b'1' } else { b'0' };
    let overlong = [b"$LUX,2,20,".as_slice(), &[b'1'; 90], b"*00\r\n"].concat();
    let inputs: Vec<Vec<u8>> = vec![
        sample_line(0, 0, 1.0),
        b"hello, world\r\n".to_vec(),
        b"$LUX,1,10".to_vec(), // partial: cut by the next `$`
        sample_line(1, 10, 1.0),
        bad_checksum,
        frame(b"LUX,2,20,nan"),
        overlong,
        frame(b"LUX,2,20,-3.00"),
        vec![0x00, 0xff, 0x80, b'\n'],
        sample_line(2, 20, 2.0),
        sample_line(3, 30, 3.0),
    ];
    for bytes in &inputs {
        rig.write(bytes);
    }
    let samples = rig.bus.samples(4, Duration::from_secs(10));
    assert_eq!(
        seqs_and_flags(&samples),
        [(0, LightFlags::FIRST_AFTER_RESET), (1, LightFlags::NONE), (2, LightFlags::NONE), (3, LightFlags::NONE)]
    );
    assert!(samples.iter().all(|s| s.value.is_finite()));
    let health = rig.bus.health_where(Duration::from_secs(10), |h| h.counters[slot::SAMPLES_PUBLISHED] == 4);
    let c = match health {
        Some(h) => h.counters,
        None => panic!("no health record with 4 samples; stderr:\n{}", rig.driver.stderr_text()),
    };
    assert_eq!(c[slot::BAD_CHECKSUM], 1);
    // Two garbage runs, the partial line, the overlong line.
    assert_eq!(c[slot::BAD_LINE], 4);
    // nan and -3.00.
    assert_eq!(c[slot::BAD_VALUE], 2);
    assert_eq!((c[slot::GAPS], c[slot::DEVICE_RESETS], c[slot::RECONNECTS], c[slot::READ_ERRORS]), (0, 0, 0, 0));
    // Nothing after the junk either.
    assert!(rig.bus.samples(1, Duration::from_millis(300)).is_empty());
    assert!(rig.driver.status().is_none());
}

#[test]
fn banner_restart_gap_and_device_error_set_the_flags() {
    let mut rig = Rig::start();
    let inputs: Vec<Vec<u8>> = vec![
        sample_line(0, 100, 1.0),
        sample_line(1, 110, 1.0),
        boot_line(), // board rebooted mid-stream
        sample_line(0, 5, 1.0),
        sample_line(1, 15, 1.0),
        sample_line(4, 45, 1.0), // 2 and 3 lost
        sample_line(5, 55, 1.0),
        sample_line(1, 12, 1.0), // restart without a banner
        sample_line(2, 22, 1.0),
        error_line(3, 32, 2), // slot 3 had no value
        sample_line(4, 42, 1.0),
    ];
    for bytes in &inputs {
        rig.write(bytes);
    }
    let samples = rig.bus.samples(9, Duration::from_secs(10));
    let r = LightFlags::FIRST_AFTER_RESET;
    let g = LightFlags::AFTER_GAP;
    let n = LightFlags::NONE;
    assert_eq!(seqs_and_flags(&samples), [(0, r), (1, n), (0, r), (1, n), (4, g), (5, n), (1, r), (2, n), (4, g)]);
    let health = rig.bus.health_where(Duration::from_secs(10), |h| h.counters[slot::SAMPLES_PUBLISHED] == 9);
    let c = health.map(|h| h.counters).unwrap_or_default();
    assert_eq!((c[slot::GAPS], c[slot::DEVICE_RESETS]), (2, 2));
}

#[test]
fn an_open_but_silent_port_is_reported_degraded_and_recovers() {
    let mut rig = Rig::start();
    rig.write(&sample_line(0, 0, 2.0));
    assert_eq!(rig.bus.samples(1, Duration::from_secs(10)).len(), 1);
    // Nothing more, and then only garbage: after 1 s without a valid sample, Degraded.
    let quiet_from = std::time::Instant::now();
    rig.write(b"noise without a line end ");
    let silent = rig.bus.health_where(Duration::from_secs(10), |h| h.fault == fault::DEVICE_TIMEOUT);
    let after = quiet_from.elapsed();
    assert_eq!(
        silent.map(|h| h.health_state()),
        Some(Some(HealthState::Degraded)),
        "stderr:\n{}",
        rig.driver.stderr_text()
    );
    assert!(after >= Duration::from_millis(900), "reported silent after only {after:?}");
    assert!(
        rig.driver.stderr_text().contains("no valid light sample for 1 s"),
        "stderr:\n{}",
        rig.driver.stderr_text()
    );
    // Valid lines again: Running, without a reconnect.
    rig.write(b"\n");
    rig.write(&sample_line(1, 10, 2.5));
    let running = rig.bus.health_where(Duration::from_secs(10), |h| h.health_state() == Some(HealthState::Running));
    assert_eq!(running.map(|h| (h.fault, h.counters[slot::RECONNECTS])), Some((fault::NONE, 0)));
    assert!(rig.driver.status().is_none());
}

#[test]
fn unplug_and_replug_resume_without_exiting() {
    let mut rig = Rig::start();
    for i in 0..5u32 {
        rig.write(&sample_line(i, 10 * i, 5.0));
    }
    assert_eq!(rig.bus.samples(5, Duration::from_secs(10)).len(), 5);

    // Unplug: closing the master hangs up the driver's end.
    rig.pty = None;
    let degraded = rig.bus.health_state(HealthState::Degraded, Duration::from_secs(10));
    assert_eq!(degraded.map(|h| h.fault), Some(fault::DEVICE_DISCONNECTED), "stderr:\n{}", rig.driver.stderr_text());
    assert!(rig.driver.status().is_none());

    // Replug a new board at the same path; it keeps sending until the driver listens.
    let pty = Pty::open();
    rig.link.point_to(&pty);
    rig.pty = Some(pty);
    let mut resumed = Vec::new();
    let deadline = Deadline::after(Duration::from_secs(10));
    let mut seq = 100u32;
    while resumed.is_empty() && !deadline.passed() {
        rig.write(&sample_line(seq, 10 * seq, 7.0));
        seq += 1;
        resumed = rig.bus.samples(1, Duration::from_millis(100));
    }
    assert!(!resumed.is_empty(), "no sample after replug; stderr:\n{}", rig.driver.stderr_text());
    assert!(resumed[0].device_seq >= 100 && resumed[0].value == 7.0);
    assert_eq!(resumed[0].flags, LightFlags::FIRST_AFTER_RESET);
    assert_eq!(resumed[0].seq, 6, "bus seq continues across the reconnect");
    let running = rig.bus.health_where(Duration::from_secs(10), |h| {
        h.health_state() == Some(HealthState::Running) && h.counters[slot::RECONNECTS] == 1
    });
    let c = running.map(|h| h.counters).unwrap_or_default();
    assert_eq!((c[slot::RECONNECTS], c[slot::READ_ERRORS]), (1, 1));
    let stderr = rig.driver.stderr_text();
    assert_eq!(stderr.matches("serial port lost").count(), 1, "{stderr}");
    assert!(rig.driver.status().is_none());
}

#[test]
fn sigterm_exits_0_promptly_with_a_stopping_record() {
    let mut rig = Rig::start();
    rig.write(&sample_line(0, 0, 1.0));
    assert_eq!(rig.bus.samples(1, Duration::from_secs(10)).len(), 1);
    rig.driver.terminate();
    let status = rig.driver.wait_timeout(Duration::from_secs(2));
    assert_eq!(status.and_then(|s| s.code()), Some(0), "stderr:\n{}", rig.driver.stderr_text());
    assert!(rig.bus.health_state(HealthState::Stopping, Duration::from_secs(2)).is_some());
}

#[test]
fn sigterm_while_disconnected_exits_0_promptly() {
    let mut rig = Rig::start();
    rig.pty = None;
    assert!(rig.bus.health_state(HealthState::Degraded, Duration::from_secs(10)).is_some());
    rig.driver.terminate();
    assert_eq!(rig.driver.wait_timeout(Duration::from_secs(2)).and_then(|s| s.code()), Some(0));
}

#[test]
fn missing_port_at_startup_exits_3_naming_the_port() {
    let link = port_link();
    let port = link.path().to_string_lossy().into_owned();
    let bus = Bus::new();
    let (code, _, stderr) = run_to_exit(&["--port", &port, "--prefix", bus.prefix()], Duration::from_secs(10));
    assert_eq!(code, Some(3), "{stderr}");
    assert!(stderr.contains(&port) && stderr.contains("not found"), "{stderr}");
}

#[test]
fn busy_port_at_startup_exits_3_naming_the_port() {
    let pty = Pty::open();
    let link = port_link();
    link.point_to(&pty);
    let slave = pty.slave_fd().or_panic("the test holds the slave");
    rustix::fs::flock(slave, rustix::fs::FlockOperation::NonBlockingLockExclusive).or_panic("flock the slave");
    let port = link.path().to_string_lossy().into_owned();
    let bus = Bus::new();
    let (code, _, stderr) = run_to_exit(&["--port", &port, "--prefix", bus.prefix()], Duration::from_secs(10));
    assert_eq!(code, Some(3), "{stderr}");
    assert!(stderr.contains(&port) && stderr.contains("busy"), "{stderr}");
}

#[test]
fn wait_for_port_starts_degraded_and_picks_the_port_up() {
    let link = port_link();
    let bus = Bus::new();
    let config = fast_config(link.dir()).to_string_lossy().into_owned();
    let port = link.path().to_string_lossy().into_owned();
    let mut driver = spawn_driver(
        &["--config", &config, "--port", &port, "--prefix", bus.prefix(), "--wait-for-port"],
        link.dir(),
        &[],
    );
    let degraded = bus.health_state(HealthState::Degraded, Duration::from_secs(10));
    assert_eq!(degraded.map(|h| h.fault), Some(fault::DEVICE_DISCONNECTED), "stderr:\n{}", driver.stderr_text());
    let mut pty = Pty::open();
    link.point_to(&pty);
    assert!(
        bus.health_state(HealthState::Running, Duration::from_secs(10)).is_some(),
        "stderr:\n{}",
        driver.stderr_text()
    );
    pty.write(&sample_line(0, 0, 3.5));
    let samples = bus.samples(1, Duration::from_secs(10));
    assert_eq!(samples.first().map(|s| (s.value, s.flags)), Some((3.5, LightFlags::FIRST_AFTER_RESET)));
    // The first open is not a reconnect.
    let h = bus.health_where(Duration::from_secs(10), |h| h.counters[slot::SAMPLES_PUBLISHED] == 1);
    assert_eq!(h.map(|h| h.counters[slot::RECONNECTS]), Some(0));
    assert!(driver.status().is_none());
}

#[test]
fn bad_config_exits_2_naming_the_key() {
    let dir = ok(tempfile::tempdir());
    let unknown = dir.path().join("unknown.toml");
    ok(std::fs::write(&unknown, "[serial]\nbaudrate = 9600\n"));
    let (code, _, stderr) = run_to_exit(&["--config", &unknown.to_string_lossy()], Duration::from_secs(10));
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("baudrate"), "{stderr}");

    let inverted = dir.path().join("inverted.toml");
    ok(std::fs::write(&inverted, "[serial]\nreconnect_min_ms = 5000\n"));
    let (code, _, stderr) = run_to_exit(&["--config", &inverted.to_string_lossy()], Duration::from_secs(10));
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("serial.reconnect_min_ms"), "{stderr}");

    // The keys every process shares are refused as the file is read, by their dotted key.
    for (text, key) in [("[bus]\nprefix = \"has space\"\n", "bus.prefix"), ("log_level = \"loud\"\n", "log_level")] {
        let file = dir.path().join("shared.toml");
        ok(std::fs::write(&file, text));
        let (code, _, stderr) = run_to_exit(&["--config", &file.to_string_lossy()], Duration::from_secs(10));
        assert_eq!(code, Some(2), "{text}: {stderr}");
        assert!(stderr.contains(&format!("`{key}`")), "{text}: {stderr}");
    }

    for (args, key) in [
        (["--baud", "0"], "serial.baud"),
        (["--port", ""], "serial.port"),
        (["--max-value=-1", "--prefix=x"], "parser.max_value"),
    ] {
        let (code, _, stderr) = run_to_exit(&args, Duration::from_secs(10));
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(key), "{args:?}: {stderr}");
    }
    // Their flags are parsed by their rule: clap refuses them, naming the flag (its usage
    // exit code is the config exit code, 2).
    for (args, flag) in
        [(["--prefix", "has space"], "--prefix <PREFIX>"), (["--log-level", "loud"], "--log-level <LEVEL>")]
    {
        let (code, _, stderr) = run_to_exit(&args, Duration::from_secs(10));
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(&format!("invalid value '{}' for '{flag}'", args[1])), "{args:?}: {stderr}");
    }
    let (code, _, _) = run_to_exit(&["--no-such-flag"], Duration::from_secs(10));
    assert_eq!(code, Some(2));
}

#[test]
fn help_exits_0_and_documents_every_flag() {
    let (code, stdout, _) = run_to_exit(&["--help"], Duration::from_secs(10));
    assert_eq!(code, Some(0));
    for flag in ["--config", "--port", "--baud", "--prefix", "--max-value", "--wait-for-port", "--log-level"] {
        assert!(stdout.contains(flag), "--help lacks {flag}:\n{stdout}");
    }
}

/// Reads sd_notify datagrams until one contains `wanted` or `timeout` passes.
fn notify_until(socket: &std::os::unix::net::UnixDatagram, wanted: &str, timeout: Duration) -> Vec<String> {
    let deadline = Deadline::after(timeout);
    let mut seen = Vec::new();
    let mut buf = [0u8; 512];
    while !deadline.passed() {
        if let Ok(n) = socket.recv(&mut buf) {
            let msg = String::from_utf8_lossy(&buf[..n]).into_owned();
            let done = msg.lines().any(|l| l == wanted);
            seen.push(msg);
            if done {
                break;
            }
        }
    }
    seen
}

#[test]
fn sd_notify_ready_after_open_watchdog_while_running_stopping_on_exit() {
    let pty = Pty::open();
    let link = port_link();
    let socket_path = link.dir().join("notify.sock");
    let socket = ok(std::os::unix::net::UnixDatagram::bind(&socket_path));
    ok(socket.set_read_timeout(Some(Duration::from_millis(50))));
    let bus = Bus::new();
    let port = link.path().to_string_lossy().into_owned();
    let notify = socket_path.to_string_lossy().into_owned();
    let args = ["--port", port.as_str(), "--prefix", bus.prefix()];
    let env = [("NOTIFY_SOCKET", notify.as_str()), ("WATCHDOG_USEC", "200000")];

    // Missing port: no READY before the exit.
    let mut missing = spawn_driver(&args, link.dir(), &env);
    assert_eq!(missing.wait_timeout(Duration::from_secs(10)).and_then(|s| s.code()), Some(3));
    let mut buf = [0u8; 512];
    while let Ok(n) = socket.recv(&mut buf) {
        assert!(!String::from_utf8_lossy(&buf[..n]).contains("READY=1"), "READY sent for a missing port");
    }

    link.point_to(&pty);
    let mut driver = spawn_driver(&args, link.dir(), &env);
    let seen = notify_until(&socket, "READY=1", Duration::from_secs(10));
    assert!(seen.iter().any(|m| m.contains("READY=1")), "{seen:?}; stderr:\n{}", driver.stderr_text());
    // WATCHDOG_USEC=200000: pings every 100 ms.
    let seen = notify_until(&socket, "WATCHDOG=1", Duration::from_secs(10));
    assert!(seen.iter().any(|m| m.contains("WATCHDOG=1")), "{seen:?}");
    driver.terminate();
    let seen = notify_until(&socket, "STOPPING=1", Duration::from_secs(10));
    assert!(seen.iter().any(|m| m.contains("STOPPING=1")), "{seen:?}");
    assert_eq!(driver.wait_timeout(Duration::from_secs(5)).and_then(|s| s.code()), Some(0));
}
