//! Helpers for the process tests: run the real binary (the test kit's `Spawn`) on fresh
//! ptys in a temp dir, talk to its ports (the kit's `Terminal`), read its truth CSV (with
//! `lightseek_tb3_sim::truth`'s own row type). Process tests take a file lock (the kit's `exclusive`)
//! so that they run one at a time even when the harness runs test binaries in parallel
//! (the loop is real-time).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::ExitStatus;
use std::time::Duration;

use lightseek_dxl::Parser;
use lightseek_dxl::packet::Packet;
use lightseek_testkit::lock::{ExclusiveLock, exclusive};
use lightseek_testkit::process::{Output, Spawn, TestProcess};
use lightseek_testkit::pty::Terminal;
use lightseek_testkit::temp::TempDir;
use lightseek_testkit::{Deadline, OrPanic, temp_dir, wait_until};

pub(crate) use lightseek_tb3_sim::truth::TruthRow as Row;

/// The simulator binary.
pub(crate) const EXE: &str = env!("CARGO_BIN_EXE_tb3-sim");

/// Holds the process tests' lock for the test's lifetime.
pub(crate) fn serialize() -> ExclusiveLock {
    exclusive("tb3-sim-process-tests")
}

/// A running simulator.
pub(crate) struct Sim {
    /// The process (stopped when dropped).
    pub process: TestProcess,
    /// Its temp dir (ports, CSV).
    pub dir: TempDir,
    /// The light port symlink.
    pub light: PathBuf,
    /// The motor port symlink.
    pub motor: PathBuf,
    /// The truth CSV.
    pub csv: PathBuf,
    /// Its bus prefix.
    pub prefix: String,
    /// CLOCK_MONOTONIC when the symlinks were first seen: within ~10 ms after the
    /// simulator's time zero.
    pub t0_ns: u64,
    _guard: ExclusiveLock,
}

impl Sim {
    /// Starts the simulator playing `motor`, with `extra` arguments, under a fresh prefix.
    pub(crate) fn start(motor: &str, extra: &[&str]) -> Sim {
        let prefix = lightseek_testkit::bus::unique_names("tb3sim-test").prefix().to_owned();
        Sim::start_with_prefix(motor, &prefix, extra)
    }

    /// As [`Sim::start`] under a given bus prefix (open subscribers on it first).
    pub(crate) fn start_with_prefix(motor: &str, prefix: &str, extra: &[&str]) -> Sim {
        let guard = serialize();
        let dir = temp_dir("tb3-sim");
        let light = dir.path().join("light");
        let motor_port = dir.path().join("motor");
        let csv = dir.path().join("truth.csv");
        let prefix = prefix.to_owned();
        let process = Spawn::path(EXE)
            .arg("--light-port")
            .arg(&light)
            .arg("--motor-port")
            .arg(&motor_port)
            .args(["--motor", motor, "--prefix", &prefix])
            .arg("--truth-csv")
            .arg(&csv)
            .args(extra)
            .stderr(Output::Inherit)
            .stop_grace(Duration::from_secs(10))
            .spawn();
        let mut sim = Sim { process, dir, light, motor: motor_port, csv, prefix, t0_ns: 0, _guard: guard };
        wait_for(Duration::from_secs(10), || sim.light.exists() && sim.motor.exists(), "pty symlinks");
        sim.t0_ns = lightseek_runtime::clock::monotonic_ns();
        sim
    }

    /// SIGTERM, then wait (at most 10 s).
    pub(crate) fn stop(&mut self) -> ExitStatus {
        self.process.stop(Duration::from_secs(10)).or_panic("tb3-sim did not exit within 10 s of SIGTERM")
    }
}

/// Waits for `cond` at most `limit`; a timeout fails the test naming `what`.
pub(crate) fn wait_for(limit: Duration, cond: impl FnMut() -> bool, what: &str) {
    wait_until(what, limit, Duration::from_millis(10), cond);
}

/// Opens one of the simulator's ports as its host would.
pub(crate) fn open_port(path: &Path) -> Terminal {
    Terminal::open(path)
}

/// Reads whatever arrives for `dur`, with the CLOCK_MONOTONIC time of each chunk.
pub(crate) fn read_for(port: &mut Terminal, dur: Duration) -> Vec<(u64, Vec<u8>)> {
    port.read_chunks_for(dur)
}

/// One status packet: id, error byte, params.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Status {
    /// The id that answered.
    pub id: u8,
    /// Its error byte.
    pub error: u8,
    /// Its parameters.
    pub params: Vec<u8>,
}

/// A minimal Dynamixel 2.0 host on the motor port, built from lightseek-dxl's encoders and
/// parser.
pub(crate) struct DxlHost {
    /// The port.
    pub port: Terminal,
    parser: Parser<1024>,
}

impl DxlHost {
    /// Opens the motor port.
    pub(crate) fn open(path: &Path) -> DxlHost {
        DxlHost { port: open_port(path), parser: Parser::new() }
    }

    /// Sends `frame` and collects `expect` status packets (waiting at most 1 s).
    pub(crate) fn transact(&mut self, frame: &[u8], expect: usize) -> Vec<Status> {
        self.transact_within(frame, expect, Duration::from_secs(1))
    }

    /// Status frames with a bad CRC seen so far.
    pub(crate) fn bad_crc(&self) -> u64 {
        self.parser.stats().bad_crc
    }

    /// As [`Self::transact`], waiting at most `limit`.
    pub(crate) fn transact_within(&mut self, frame: &[u8], expect: usize, limit: Duration) -> Vec<Status> {
        self.port.write(frame);
        let mut got = Vec::new();
        let deadline = Deadline::after(limit);
        let mut buf = [0u8; 1024];
        while got.len() < expect && !deadline.passed() {
            let n =
                self.port.read_timeout(&mut buf, deadline.remaining().min(Duration::from_millis(50))).or_panic("read");
            self.parser.push_slice(&buf[..n], |p| {
                if let Packet::Status(s) = p {
                    got.push(Status { id: s.id, error: s.error.byte(), params: s.params.to_vec() });
                }
            });
        }
        got
    }

    /// Sends `frame` and expects no answer (broadcast Sync Write).
    pub(crate) fn send(&mut self, frame: &[u8]) {
        self.port.write(frame);
    }
}

/// Builds a frame with one of lightseek-dxl's encoders.
pub(crate) fn frame(encode: impl FnOnce(&mut [u8]) -> Result<usize, lightseek_dxl::EncodeError>) -> Vec<u8> {
    let mut buf = [0u8; 512];
    let n = encode(&mut buf).expect("encodes");
    buf[..n].to_vec()
}

/// The header the CSV must start with: [`lightseek_tb3_sim::truth::COLUMNS`].
pub(crate) fn header() -> String {
    lightseek_tb3_sim::truth::COLUMNS.join(",")
}

/// The CSV's header line and its rows, read back with the writer's own row type.
pub(crate) fn read_csv(path: &Path) -> (String, Vec<Row>) {
    let text = std::fs::read_to_string(path).or_panic("read the truth CSV");
    let header = text.lines().next().unwrap_or_default().to_owned();
    (header, lightseek_tb3_sim::truth::parse(&text).or_panic("parse the truth CSV"))
}

/// Rows whose mono_ns lies in `[from, to)`.
pub(crate) fn between(rows: &[Row], from_ns: u64, to_ns: u64) -> Vec<Row> {
    rows.iter().filter(|r| r.mono_ns >= from_ns && r.mono_ns < to_ns).copied().collect()
}
