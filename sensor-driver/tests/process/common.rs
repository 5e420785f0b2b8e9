//! What the process tests share on top of lightseek-testkit: the sensor board's lines, the
//! driver process on a pty behind a symlink, and the bus subscribers the driver feeds.

use std::path::{Path, PathBuf};
use std::time::Duration;

use lightseek_bus::{Health, HealthState, LightSample, ProcessKind, TopicSubscriber};
use lightseek_lux::{MAX_FORMATTED_LEN, SensorKind, format_boot, format_error, format_frame, format_sample};
use lightseek_testkit::bus::{SubscriberExt, TestBus};
use lightseek_testkit::ok;
use lightseek_testkit::process::{Output, Spawn, TestProcess};
use lightseek_testkit::pty::{PortLink, Pty};

/// `$LUX,<seq>,<ms>,<value>*XX\r\n`.
pub(crate) fn sample_line(seq: u32, device_ms: u32, value: f64) -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    let n = ok(format_sample(seq, device_ms, value, &mut out));
    out[..n].to_vec()
}

/// `$<body>*XX\r\n` with a correct checksum around any body.
pub(crate) fn frame(body: &[u8]) -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    let n = ok(format_frame(body, &mut out));
    out[..n].to_vec()
}

/// A boot banner.
pub(crate) fn boot_line() -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    let n = ok(format_boot("1.0.0", SensorKind::Photodiode, 100.0, &mut out));
    out[..n].to_vec()
}

/// A device error line.
pub(crate) fn error_line(seq: u32, device_ms: u32, code: u32) -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    let n = ok(format_error(seq, device_ms, code, &mut out));
    out[..n].to_vec()
}

/// The port path the driver is given: a symlink in a temp dir, re-pointable to a new pty.
pub(crate) fn port_link() -> PortLink {
    PortLink::new("lightsensor")
}

/// Starts the driver with `args` (and extra environment variables, e.g. `NOTIFY_SOCKET`);
/// its stderr goes to a file in `log_dir`. Stopped with SIGTERM (then SIGKILL) when dropped.
pub(crate) fn spawn_driver(args: &[&str], log_dir: &Path, env: &[(&str, &str)]) -> TestProcess {
    Spawn::bin("sensor-driver")
        .args(args)
        .envs(env.iter().copied())
        .stdout(Output::Null)
        .stderr(Output::File(log_dir.join("driver-stderr.log")))
        .spawn()
}

/// Runs the binary to completion (killed, and the test failed, after `timeout`); returns
/// (code, stdout, stderr).
pub(crate) fn run_to_exit(args: &[&str], timeout: Duration) -> (Option<i32>, String, String) {
    let done = Spawn::bin("sensor-driver").args(args).run(timeout);
    (done.code(), done.stdout, done.stderr)
}

/// The test's view of the bus: a light and a health subscriber under a unique prefix,
/// opened before the driver starts so nothing it publishes is missed.
pub(crate) struct Bus {
    pub light: TopicSubscriber<LightSample>,
    pub health: TopicSubscriber<Health>,
    bus: TestBus,
}

impl Bus {
    pub(crate) fn new() -> Self {
        let bus = TestBus::new("lightseek-test-sd");
        let light = bus.subscribe(bus.names().light());
        let health = bus.subscribe(bus.names().health(ProcessKind::SensorDriver));
        Self { light, health, bus }
    }

    pub(crate) fn prefix(&self) -> &str {
        self.bus.prefix()
    }

    /// Takes whatever light samples are buffered now, without waiting.
    pub(crate) fn drain(&self, into: &mut Vec<LightSample>) {
        into.extend(self.light.drain());
    }

    /// Collects light samples until `n` arrived or `timeout` passed.
    pub(crate) fn samples(&self, n: usize, timeout: Duration) -> Vec<LightSample> {
        self.light.collect_n(n, timeout)
    }

    /// The first health record matching `pred` within `timeout`.
    pub(crate) fn health_where(&self, timeout: Duration, pred: impl Fn(&Health) -> bool) -> Option<Health> {
        self.health.first_where(timeout, pred)
    }

    /// Waits for a record in `state`.
    pub(crate) fn health_state(&self, state: HealthState, timeout: Duration) -> Option<Health> {
        self.health_where(timeout, |h| h.health_state() == Some(state))
    }
}

/// A config file for faster tests: health every 100 ms, reconnect at most every 400 ms.
pub(crate) fn fast_config(dir: &Path) -> PathBuf {
    let path = dir.join("sensor-driver.toml");
    ok(std::fs::write(&path, "[serial]\nreconnect_min_ms = 50\nreconnect_max_ms = 400\n[health]\nperiod_ms = 100\n"));
    path
}

/// A pty, its symlink, the bus, and the driver running on them (waited until it reports
/// Running).
pub(crate) struct Rig {
    pub pty: Option<Pty>,
    pub link: PortLink,
    pub bus: Bus,
    pub driver: TestProcess,
}

impl Rig {
    pub(crate) fn start() -> Self {
        let pty = Pty::open();
        let link = port_link();
        link.point_to(&pty);
        let bus = Bus::new();
        let config = fast_config(link.dir());
        let port = link.path();
        let args = [
            "--config",
            &config.to_string_lossy(),
            "--port",
            &port.to_string_lossy(),
            "--prefix",
            bus.prefix(),
            "--log-level",
            "debug",
        ]
        .map(str::to_owned);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut driver = spawn_driver(&args, link.dir(), &[]);
        if bus.health_state(HealthState::Running, Duration::from_secs(15)).is_none() {
            let status = driver.status();
            panic!("driver did not report Running (exit: {status:?}); stderr:\n{}", driver.stderr_text());
        }
        Self { pty: Some(pty), link, bus, driver }
    }

    /// Writes to the current pty.
    pub(crate) fn write(&mut self, bytes: &[u8]) {
        match self.pty.as_mut() {
            Some(p) => p.write(bytes),
            None => panic!("no pty plugged in"),
        }
    }
}
