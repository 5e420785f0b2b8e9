//! Test harness: an emulated Dynamixel device (`lightseek-emu`'s fake OpenCR or XL430 pair,
//! with its one fault model) served on a pseudo-terminal behind a symlink (the test kit's
//! `Pty` and `PortLink`, so a test can unplug and replug), the real `motor-bridge` binary as
//! a child process (the kit's `Spawn`), and the bridge's bus side (a WheelCommand publisher,
//! Health and WheelState subscribers on the kit's `TestBus`).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::os::fd::AsRawFd;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use lightseek_bus::{Health, TopicPublisher, TopicSubscriber, WheelCommand, WheelState};
use lightseek_dxl::Instruction;
use lightseek_dxl::instruction::{SyncWriteParams, WriteParams};
use lightseek_dxl::table::{opencr, xl430};
use lightseek_emu::{FakeOpencr, FakeXl430Pair, MotorBus, MotorDevice, MotorFaults};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_tb3::{DiffDriveGeometry, WheelSpeeds, wheels_to_twist};
use lightseek_testkit::OrPanic;
use lightseek_testkit::bus::{SubscriberExt, TestBus};
use lightseek_testkit::process::{Output, Spawn, TestProcess};
use lightseek_testkit::pty::{PortLink, Pty};

/// How long a stop (SIGTERM, then SIGKILL) may take.
pub(crate) const STOP: Duration = Duration::from_secs(5);
/// How often the tests' waits look at the device's records.
pub(crate) const POLL: Duration = Duration::from_millis(5);

/// Waits until `cond` holds, checking every [`POLL`], for at most `timeout`.
pub(crate) fn wait_until(timeout: Duration, cond: impl FnMut() -> bool) -> bool {
    lightseek_testkit::try_wait_until(timeout, POLL, cond).is_some()
}

/// One instruction packet the fake device received.
#[derive(Debug, Clone)]
pub(crate) struct Rx {
    /// CLOCK_MONOTONIC when it was read.
    pub t_ns: u64,
    /// Addressed id.
    pub id: u8,
    /// Instruction.
    pub instruction: Instruction,
    /// Its parameters.
    pub params: Vec<u8>,
    /// The faults in force when it arrived.
    pub fault: MotorFaults,
}

impl Rx {
    /// `(address, data)` of a Write.
    pub(crate) fn write(&self) -> Option<(u16, &[u8])> {
        if self.instruction != Instruction::WRITE {
            return None;
        }
        WriteParams::parse(&self.params).ok().map(|w| (w.address, w.data))
    }

    /// A Write of `data.len()` bytes at `address` with these bytes.
    pub(crate) fn is_write(&self, address: u16, data: &[u8]) -> bool {
        self.write() == Some((address, data))
    }

    /// `(address, [(id, data)])` of a Sync Write.
    pub(crate) fn sync_write(&self) -> Option<(u16, SyncEntries)> {
        if self.instruction != Instruction::SYNC_WRITE {
            return None;
        }
        let p = SyncWriteParams::parse(&self.params).ok()?;
        Some((p.address, p.entries().map(|(id, d)| (id, d.to_vec())).collect()))
    }

    /// (linear x, angular z) raw of a velocity Write at 150, checking the 4 middle fields are 0.
    pub(crate) fn opencr_velocity(&self) -> Option<(i32, i32)> {
        let (address, data) = self.write()?;
        if address != opencr::CMD_VELOCITY_ADDRESS || data.len() != 24 {
            return None;
        }
        assert!(data[4..20].iter().all(|b| *b == 0), "linear y/z, angular x/y must be 0: {data:?}");
        lightseek_dxl::units::parse_opencr_velocity_command(data)
    }

    /// (left, right) raw goal velocities of a Sync Write at 104.
    pub(crate) fn xl430_goals(&self) -> Option<(i32, i32)> {
        let (address, entries) = self.sync_write()?;
        if address != xl430::GOAL_VELOCITY.address {
            return None;
        }
        let get = |id: u8| {
            entries
                .iter()
                .find(|(i, _)| *i == id)
                .and_then(|(_, d)| <[u8; 4]>::try_from(&d[..]).ok())
                .map(i32::from_le_bytes)
        };
        Some((get(1)?, get(2)?))
    }
}

/// `(id, data)` entries of a Sync Write.
pub(crate) type SyncEntries = Vec<(u8, Vec<u8>)>;

/// State shared between a test and its device thread.
struct Shared<D> {
    records: Mutex<Vec<Rx>>,
    bus: Mutex<MotorBus<D>>,
    faults: Mutex<MotorFaults>,
    stop: AtomicBool,
    /// The device's end of the line: replaced to "unplug" (None) and "replug" (a new pty).
    pty: Mutex<Option<Pty>>,
}

/// An emulated Dynamixel device on a pty; the bridge opens `path()`.
pub(crate) struct FakeDevice<D: MotorDevice + Send + 'static> {
    link: PortLink,
    shared: Arc<Shared<D>>,
    thread: Option<JoinHandle<()>>,
}

/// A pty whose slave only the bridge will hold (so its exclusive lock and its reopen after
/// an unplug behave as with a real port).
fn device_pty() -> Pty {
    let mut pty = Pty::open();
    pty.close_slave();
    pty
}

impl FakeDevice<FakeOpencr> {
    /// An OpenCR (id 200) reporting `model`.
    pub(crate) fn opencr(model: u16) -> Self {
        let mut board = FakeOpencr::new(monotonic_ns()).or_panic("fake OpenCR");
        board.table_mut().set_u16(opencr::MODEL_NUMBER.address, model).or_panic("model number");
        Self::start(board)
    }
}

impl FakeDevice<FakeXl430Pair> {
    /// XL430 wheels 1 and 2 (drive mode with an unrelated bit set, which the bridge must keep).
    pub(crate) fn xl430_pair() -> Self {
        let mut pair = FakeXl430Pair::new(monotonic_ns()).or_panic("fake XL430 pair");
        for wheel in pair.wheels_mut() {
            wheel.table_mut().set_u8(xl430::DRIVE_MODE.address, 0x04).or_panic("drive mode");
        }
        Self::start(pair)
    }
}

impl<D: MotorDevice + Send + 'static> FakeDevice<D> {
    fn start(device: D) -> Self {
        let link = PortLink::new("ttyDXL");
        let pty = device_pty();
        link.point_to(&pty);
        let shared = Arc::new(Shared {
            records: Mutex::new(Vec::new()),
            bus: Mutex::new(MotorBus::new(device)),
            faults: Mutex::new(MotorFaults::NONE),
            stop: AtomicBool::new(false),
            pty: Mutex::new(Some(pty)),
        });
        let s = Arc::clone(&shared);
        let thread = std::thread::spawn(move || serve(&s));
        Self { link, shared, thread: Some(thread) }
    }

    /// The port path to give the bridge (a symlink to the pty slave).
    pub(crate) fn path(&self) -> std::path::PathBuf {
        self.link.path()
    }

    /// The temp dir (for config files, logs and sockets).
    pub(crate) fn dir(&self) -> &Path {
        self.link.dir()
    }

    /// Sets the reply faults from now on.
    pub(crate) fn set_fault(&self, faults: MotorFaults) {
        *self.shared.faults.lock().or_panic("faults lock") = faults;
    }

    /// Everything received so far.
    pub(crate) fn records(&self) -> Vec<Rx> {
        self.shared.records.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// How many instructions were received so far.
    pub(crate) fn record_count(&self) -> usize {
        self.shared.records.lock().map(|r| r.len()).unwrap_or(0)
    }

    /// Runs `f` on the emulated device.
    pub(crate) fn with_device<R>(&self, f: impl FnOnce(&mut D) -> R) -> R {
        let mut bus = self.shared.bus.lock().or_panic("device lock");
        f(bus.device_mut())
    }

    /// Pulls the plug: the pty goes away (the bridge's port hangs up) and the port path
    /// disappears.
    pub(crate) fn unplug(&self) {
        *self.shared.pty.lock().or_panic("pty lock") = None;
        self.link.remove();
    }

    /// Plugs a new pty in under the same path.
    pub(crate) fn replug(&self) {
        let pty = device_pty();
        self.link.point_to(&pty);
        *self.shared.pty.lock().or_panic("pty lock") = Some(pty);
    }
}

impl<D: MotorDevice + Send + 'static> Drop for FakeDevice<D> {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take()
            && t.join().is_err()
        {
            eprintln!("fake device thread panicked");
        }
    }
}

/// The device thread: reads what the bridge wrote, lets the emulator answer through the
/// faults, records every instruction, and advances the device's clock (its watchdogs).
fn serve<D: MotorDevice>(shared: &Shared<D>) {
    let mut buf = [0u8; 512];
    while !shared.stop.load(Ordering::SeqCst) {
        let now_ns = monotonic_ns();
        if let Ok(mut bus) = shared.bus.lock() {
            bus.device_mut().tick(now_ns).or_panic("device tick");
        }
        let Ok(mut guard) = shared.pty.lock() else { return };
        let Some(pty) = guard.as_mut() else {
            drop(guard);
            std::thread::sleep(Duration::from_millis(2));
            continue;
        };
        // An error means nobody has the slave open (EIO / POLLHUP): wait for the bridge.
        let n = pty.master().read_timeout(&mut buf, Duration::from_millis(5)).unwrap_or(0);
        if n == 0 {
            drop(guard);
            std::thread::sleep(Duration::from_millis(1));
            continue;
        }
        let faults = shared.faults.lock().map(|f| *f).unwrap_or_default();
        let mut replies: Vec<u8> = Vec::new();
        let Ok(mut bus) = shared.bus.lock() else { return };
        let mut records = Vec::new();
        let served = bus.receive(&buf[..n], monotonic_ns(), faults, |exchange| {
            records.push(Rx {
                t_ns: monotonic_ns(),
                id: exchange.packet.id,
                instruction: exchange.packet.instruction,
                params: exchange.packet.params.to_vec(),
                fault: faults,
            });
            replies.extend_from_slice(exchange.reply);
        });
        drop(bus);
        served.or_panic("fake device answer");
        if let Ok(mut r) = shared.records.lock() {
            r.extend(records);
        }
        if !replies.is_empty() {
            use std::io::Write;
            let mut master = pty.master().file();
            if let Err(e) = master.write_all(&replies) {
                eprintln!("fake device: reply not written on fd {}: {e}", master.as_raw_fd());
            }
        }
    }
}

/// Starts `motor-bridge` with `args`, logging at debug to `<dir>/bridge.log` (read it with
/// `stderr_text`: a file is complete once the process exited, a pipe's reader may lag).
pub(crate) fn spawn_bridge<S: AsRef<std::ffi::OsStr>>(dir: &Path, args: &[S]) -> TestProcess {
    spawn_bridge_with_env(dir, args, &[])
}

/// As [`spawn_bridge`], with extra environment variables.
pub(crate) fn spawn_bridge_with_env<S: AsRef<std::ffi::OsStr>>(
    dir: &Path,
    args: &[S],
    env: &[(&str, &str)],
) -> TestProcess {
    Spawn::path(env!("CARGO_BIN_EXE_motor-bridge"))
        .args(args)
        .envs(env.iter().copied())
        .env("RUST_LOG", "motor_bridge=debug,info")
        .stderr(Output::File(dir.join("bridge.log")))
        .stop_grace(STOP)
        .spawn()
}

/// The test's side of the bus.
pub(crate) struct Bus {
    commands: Option<TopicPublisher<WheelCommand>>,
    /// The bridge's Health records.
    pub health: TopicSubscriber<Health>,
    /// The bridge's WheelState.
    pub states: TopicSubscriber<WheelState>,
    bus: TestBus,
}

impl Bus {
    /// Fresh services under a unique prefix, subscribed before the bridge starts.
    pub(crate) fn new() -> Self {
        let bus = TestBus::new("lightseek-test-bridge");
        let names = bus.names().clone();
        Self {
            commands: Some(bus.publish(names.wheel_cmd())),
            health: bus.subscribe(names.health(lightseek_bus::ProcessKind::MotorBridge)),
            states: bus.subscribe(names.wheel_state()),
            bus,
        }
    }

    /// The prefix, for `--prefix`.
    pub(crate) fn prefix(&self) -> &str {
        self.bus.prefix()
    }

    /// Publishes wheel speeds (now-stamped) and, as the daemon does, the same motion as a
    /// twist (Burger geometry); returns the seq.
    pub(crate) fn send(&self, left_radps: f64, right_radps: f64) -> u64 {
        let twist = wheels_to_twist(WheelSpeeds { left_radps, right_radps }, &DiffDriveGeometry::TB3_BURGER);
        let c = WheelCommand {
            t_ns: monotonic_ns(),
            left_radps,
            right_radps,
            linear_mps: twist.linear_mps,
            angular_radps: twist.angular_radps,
            ..WheelCommand::zeroed()
        };
        self.commands.as_ref().or_panic("publisher dropped").send(c).or_panic("send command")
    }

    /// Drops the command publisher (as a daemon exiting does): PUBLISHER_DISCONNECTED.
    pub(crate) fn drop_publisher(&mut self) {
        self.commands = None;
    }

    /// Publishes `(left, right)` every 20 ms until `done()` or `timeout`; true if done.
    pub(crate) fn pump(
        &self,
        left_radps: f64,
        right_radps: f64,
        timeout: Duration,
        mut done: impl FnMut() -> bool,
    ) -> bool {
        let deadline = lightseek_testkit::Deadline::after(timeout);
        loop {
            self.send(left_radps, right_radps);
            if done() {
                return true;
            }
            if deadline.passed() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The newest Health record satisfying `pred`, waiting up to `timeout` for one.
    pub(crate) fn health_where(&self, timeout: Duration, pred: impl FnMut(&Health) -> bool) -> Option<Health> {
        self.health.latest_where(timeout, pred)
    }

    /// Drains WheelState samples received so far.
    pub(crate) fn drain_states(&self) -> Vec<WheelState> {
        self.states.drain()
    }
}

/// The standard arguments for a bridge on `device` under `bus`'s prefix.
pub(crate) fn args<D: MotorDevice + Send + 'static>(device: &FakeDevice<D>, bus: &Bus, mode: &str) -> Vec<String> {
    let port = device.path().to_str().or_panic("utf-8 path").to_owned();
    ["--port", &port, "--prefix", bus.prefix(), "--mode", mode].map(str::to_owned).to_vec()
}
