//! Starts and stops the whole process stack against the simulated world: tb3-sim (fake
//! devices on pseudo-terminals), motor-bridge, sensor-driver and lightseekd, each a separate
//! process with its own log. Used by `lightseek-lab demo` and by the loopback tests.

use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use lightseek_core::Design;
/// The motor device kind [`StackConfig`] takes (lightseek-tb3's one enum), re-exported so the
/// loopback tests need no extra dependency.
pub use lightseek_tb3::MotorKind;
use rustix::process::{Pid, Signal, kill_process};
use thiserror::Error;

/// The processes of the stack, in start order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Proc {
    /// tb3-sim: the world and the fake devices; started first, it creates the ptys.
    Sim,
    /// motor-bridge on the fake motor pty.
    MotorBridge,
    /// sensor-driver on the fake light pty.
    SensorDriver,
    /// lightseekd, started last.
    Daemon,
}

impl Proc {
    /// Every process, in start order.
    pub const ALL: [Proc; 4] = [Proc::Sim, Proc::MotorBridge, Proc::SensorDriver, Proc::Daemon];

    /// The binary's file name (in [`StackConfig::bin_dir`]), also its log's name.
    pub fn binary(self) -> &'static str {
        match self {
            Proc::Sim => "tb3-sim",
            Proc::MotorBridge => "motor-bridge",
            Proc::SensorDriver => "sensor-driver",
            Proc::Daemon => "lightseekd",
        }
    }

    /// Its SCHED_FIFO priority under [`Scheduling::AsDeployed`]: the `CPUSchedulingPriority=`
    /// of its unit in deploy/systemd/ (a test keeps the two equal). tb3-sim stands in for the
    /// light sensor's and the OpenCR's own processors, which no load on the Pi delays: it runs
    /// at SCHED_FIFO too, below the stack so it never delays the stack either.
    pub fn fifo_priority(self) -> u8 {
        match self {
            Proc::Sim => 50,
            Proc::SensorDriver => 60,
            Proc::MotorBridge => 70,
            Proc::Daemon => 80,
        }
    }
}

/// How the stack's processes are scheduled; also the `--sched` value of the commands that
/// run the stack (`normal`, `fifo`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheduling {
    /// The normal time-sharing scheduler, as a plain user's laptop runs them.
    #[default]
    #[value(help = "the normal time-sharing scheduler")]
    Normal,
    /// As deployed: each process starts under SCHED_FIFO at its unit's priority
    /// ([`Proc::fifo_priority`]), set before exec as systemd's `CPUSchedulingPolicy=fifo` does,
    /// so work at normal priority (a build, CPU hogs) cannot preempt it; the tty layer's
    /// kernel worker that delivers serial input still runs at normal priority (docs/
    /// reliability.md, "The silent hang"). Needs root or an
    /// `RLIMIT_RTPRIO`; where the OS refuses, the process runs normally and
    /// [`Stack::fifo_refused`] says so.
    #[value(name = "fifo", help = "SCHED_FIFO at the deployed units' priorities")]
    #[serde(rename = "fifo")]
    AsDeployed,
}

/// How to run the processes, beyond what they run ([`StackConfig`]).
#[derive(Debug, Clone, Default)]
pub struct StackOptions {
    /// Their scheduler.
    pub scheduling: Scheduling,
    /// Extra environment variables for one process (e.g. `NOTIFY_SOCKET` and `WATCHDOG_USEC`,
    /// to play systemd's watchdog in a test).
    pub env: Vec<(Proc, String, String)>,
}

/// What to run.
#[derive(Debug, Clone)]
pub struct StackConfig {
    /// Directory holding the four binaries.
    pub bin_dir: PathBuf,
    /// Directory for the ptys, logs and the ground-truth CSV (created).
    pub run_dir: PathBuf,
    /// Bus prefix; unique per run so runs can share a machine.
    pub prefix: String,
    /// The motor device the simulated robot exposes (and the bridge drives).
    pub motor: MotorKind,
    /// Preset (name or path) of both the world and the controller.
    pub preset: String,
    /// The controller design lightseekd runs; `None`: the preset's.
    pub design: Option<Design>,
    /// tb3-sim's sensor noise seed; `None`: its default.
    pub seed: Option<u64>,
    /// The robot's true start heading; `None`: the preset's.
    pub start_heading_rad: Option<f64>,
    /// tb3-sim fault schedule, `T:kind:DUR,...`.
    pub faults: Option<String>,
    /// `RUST_LOG` of every process.
    pub log_level: String,
    /// Have tb3-sim write its device-side timing log ([`StackConfig::timing_log`]).
    pub timing: bool,
}

impl StackConfig {
    /// The fake light sensor's pty (tb3-sim creates it, sensor-driver opens it).
    pub fn light_port(&self) -> PathBuf {
        self.run_dir.join("light.pty")
    }

    /// The fake motor device's pty (tb3-sim creates it, motor-bridge opens it).
    pub fn motor_port(&self) -> PathBuf {
        self.run_dir.join("motor.pty")
    }

    /// tb3-sim's ground truth ([`crate::truth`] reads it).
    pub fn truth_csv(&self) -> PathBuf {
        self.run_dir.join("truth.csv")
    }

    /// tb3-sim's timing log (written when `timing` is set).
    pub fn timing_log(&self) -> PathBuf {
        self.run_dir.join("timing.csv")
    }

    /// Extra tb3-sim settings for this run (its TOML keys, e.g. `sensor =
    /// "firmware-bh1750"`), passed as `--config` when the file exists.
    pub fn sim_config(&self) -> PathBuf {
        self.run_dir.join("tb3-sim.toml")
    }

    /// Where `p`'s stderr goes.
    pub fn log(&self, p: Proc) -> PathBuf {
        self.run_dir.join(format!("{}.log", p.binary()))
    }

    fn command(&self, p: Proc) -> Command {
        let mut c = Command::new(self.bin_dir.join(p.binary()));
        c.arg("--prefix").arg(&self.prefix).env("RUST_LOG", &self.log_level);
        match p {
            Proc::Sim => {
                if self.sim_config().exists() {
                    c.arg("--config").arg(self.sim_config());
                }
                c.arg("--light-port").arg(self.light_port());
                c.arg("--motor-port").arg(self.motor_port());
                c.arg("--motor").arg(self.motor.name());
                c.arg("--preset").arg(&self.preset);
                c.arg("--truth-csv").arg(self.truth_csv());
                if let Some(s) = self.seed {
                    c.arg("--seed").arg(s.to_string());
                }
                if let Some(h) = self.start_heading_rad {
                    c.arg(format!("--start-heading={h}"));
                }
                if let Some(f) = &self.faults {
                    c.arg("--faults").arg(f);
                }
                if self.timing {
                    c.arg("--timing-log").arg(self.timing_log());
                }
            }
            Proc::MotorBridge => {
                c.arg("--port").arg(self.motor_port()).arg("--mode").arg(self.motor.name());
            }
            Proc::SensorDriver => {
                c.arg("--port").arg(self.light_port());
            }
            Proc::Daemon => {
                // The stack is started to seek: opt in (the shipped daemon starts paused).
                c.arg("--preset").arg(&self.preset).args(["--start-mode", "seeking"]);
                if let Some(d) = self.design {
                    c.arg("--design").arg(d.to_string());
                }
            }
        }
        c
    }
}

/// Why the stack could not be brought up.
#[derive(Debug, Error)]
#[allow(missing_docs)] // The fields are what the messages print.
pub enum StackError {
    /// The run directory could not be created.
    #[error("cannot create {path}: {source}")]
    RunDir { path: String, source: std::io::Error },
    /// One of the four binaries is not in `bin_dir`.
    #[error("binary {path} not found: build the workspace first (cargo build --release --bins)")]
    MissingBinary { path: String },
    /// A process or its log could not be started or opened.
    #[error("cannot start {binary}: {source}")]
    Spawn { binary: &'static str, source: std::io::Error },
    /// tb3-sim did not create its ptys in time.
    #[error("{binary} did not create {path} within {timeout_s} s; see {log}")]
    PortTimeout { binary: &'static str, path: String, timeout_s: u64, log: String },
    /// tb3-sim exited before its ptys were there.
    #[error("{binary} exited during start-up ({status}); see {log}")]
    EarlyExit { binary: &'static str, status: ExitStatus, log: String },
}

/// A running stack. Dropping it stops every process (no orphans).
pub struct Stack {
    cfg: StackConfig,
    options: StackOptions,
    /// The OS' refusal of SCHED_FIFO, once it refused ([`Scheduling::AsDeployed`]).
    fifo_refused: Option<String>,
    children: Vec<(Proc, Option<Child>)>,
    /// Restarts per process, as systemd's Restart= would do them.
    pub restarts: [u32; 4],
}

fn index(p: Proc) -> usize {
    Proc::ALL.iter().position(|q| *q == p).unwrap_or(0)
}

impl Stack {
    /// Starts the world, waits for its ptys, then the bridge, the driver and the daemon, each
    /// under the normal scheduler.
    pub fn start(cfg: StackConfig) -> Result<Stack, StackError> {
        Stack::start_with(cfg, StackOptions::default())
    }

    /// [`Stack::start`] with `options` (scheduling, extra environment), which restarts keep.
    pub fn start_with(cfg: StackConfig, options: StackOptions) -> Result<Stack, StackError> {
        std::fs::create_dir_all(&cfg.run_dir)
            .map_err(|source| StackError::RunDir { path: cfg.run_dir.display().to_string(), source })?;
        for p in Proc::ALL {
            let path = cfg.bin_dir.join(p.binary());
            if !path.exists() {
                return Err(StackError::MissingBinary { path: path.display().to_string() });
            }
        }
        let mut stack = Stack {
            children: Proc::ALL.iter().map(|p| (*p, None)).collect(),
            cfg,
            options,
            fifo_refused: None,
            restarts: [0; 4],
        };
        stack.spawn(Proc::Sim)?;
        for port in [stack.cfg.light_port(), stack.cfg.motor_port()] {
            stack.wait_for(&port, Proc::Sim, Duration::from_secs(15))?;
        }
        for p in [Proc::MotorBridge, Proc::SensorDriver, Proc::Daemon] {
            stack.spawn(p)?;
        }
        Ok(stack)
    }

    /// What the stack runs.
    pub fn config(&self) -> &StackConfig {
        &self.cfg
    }

    /// Why the processes run under the normal scheduler although [`Scheduling::AsDeployed`]
    /// was asked for (the OS' error); `None` when it was not asked for or was granted.
    pub fn fifo_refused(&self) -> Option<&str> {
        self.fifo_refused.as_deref()
    }

    fn spawn(&mut self, p: Proc) -> Result<(), StackError> {
        let fifo = self.options.scheduling == Scheduling::AsDeployed && self.fifo_refused.is_none();
        let child = match self.spawn_one(p, fifo) {
            Err(StackError::Spawn { source, .. }) if fifo && source.kind() == std::io::ErrorKind::PermissionDenied => {
                self.fifo_refused = Some(source.to_string());
                self.spawn_one(p, false)?
            }
            other => other?,
        };
        self.children[index(p)].1 = Some(child);
        Ok(())
    }

    fn spawn_one(&self, p: Proc, fifo: bool) -> Result<Child, StackError> {
        let log = File::options()
            .create(true)
            .append(true)
            .open(self.cfg.log(p))
            .map_err(|source| StackError::Spawn { binary: p.binary(), source })?;
        let mut command = self.cfg.command(p);
        for (_, key, value) in self.options.env.iter().filter(|(q, _, _)| *q == p) {
            command.env(key, value);
        }
        if fifo {
            let priority = p.fifo_priority();
            // SAFETY: the hook runs in the forked child before exec; `rt::set_fifo` is one
            // async-signal-safe syscall on a stack value, its error read from errno.
            unsafe {
                command.pre_exec(move || lightseek_runtime::rt::set_fifo(priority));
            }
        }
        command
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .map_err(|source| StackError::Spawn { binary: p.binary(), source })
    }

    fn wait_for(&mut self, path: &Path, owner: Proc, timeout: Duration) -> Result<(), StackError> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if path.exists() {
                return Ok(());
            }
            if let Some((p, status)) = self.exited().into_iter().find(|(p, _)| *p == owner) {
                return Err(StackError::EarlyExit {
                    binary: p.binary(),
                    status,
                    log: self.cfg.log(p).display().to_string(),
                });
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Err(StackError::PortTimeout {
            binary: owner.binary(),
            path: path.display().to_string(),
            timeout_s: timeout.as_secs(),
            log: self.cfg.log(owner).display().to_string(),
        })
    }

    /// Processes that have exited since the last call, with their status.
    pub fn exited(&mut self) -> Vec<(Proc, ExitStatus)> {
        let mut out = Vec::new();
        for (p, slot) in &mut self.children {
            if let Some(child) = slot
                && let Ok(Some(status)) = child.try_wait()
            {
                out.push((*p, status));
                *slot = None;
            }
        }
        out
    }

    /// Process id of a running process.
    pub fn pid(&self, p: Proc) -> Option<u32> {
        self.children[index(p)].1.as_ref().map(Child::id)
    }

    /// Sends `signal` to one process (e.g. SIGKILL for fault injection) and reaps it.
    pub fn kill(&mut self, p: Proc, signal: i32) {
        if let Some(mut child) = self.children[index(p)].1.take() {
            // Fails only for a child that already exited (reaped by the wait) or a number that
            // is no signal (then the wait's SIGKILL after 5 s ends it).
            if let Some(signal) = Signal::from_named_raw(signal) {
                kill_process(Pid::from_child(&child), signal).ok();
            }
            wait_or_kill(&mut child, Duration::from_secs(5));
        }
    }

    /// Starts a process again after it died or was killed.
    pub fn restart(&mut self, p: Proc) -> Result<(), StackError> {
        self.kill(p, libc::SIGTERM);
        self.restarts[index(p)] += 1;
        self.spawn(p)
    }

    /// Stops everything, the daemon first and the world last, each with SIGTERM and a grace
    /// period, then SIGKILL. Returns each process' exit status (None if already gone).
    pub fn stop(&mut self) -> Vec<(Proc, Option<ExitStatus>)> {
        let mut out = Vec::new();
        for p in Proc::ALL.iter().rev() {
            let status = self.children[index(*p)].1.take().map(|mut child| {
                // Fails only for a child that already exited, which the wait then reaps.
                kill_process(Pid::from_child(&child), Signal::TERM).ok();
                wait_or_kill(&mut child, Duration::from_secs(5))
            });
            out.push((*p, status.flatten()));
        }
        out
    }
}

fn wait_or_kill(child: &mut Child, grace: Duration) -> Option<ExitStatus> {
    let deadline = Instant::now() + grace;
    while Instant::now() < deadline {
        if let Ok(Some(s)) = child.try_wait() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().ok(); // it may have exited since: wait() below reaps it either way
    child.wait().ok()
}

impl Drop for Stack {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::Proc;

    /// `CPUSchedulingPriority=` of a unit in deploy/systemd/.
    fn unit_priority(unit: &str) -> u8 {
        let path = format!("{}/../../deploy/systemd/{unit}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert!(text.lines().any(|l| l.trim() == "CPUSchedulingPolicy=fifo"), "{unit} is not SCHED_FIFO");
        text.lines()
            .find_map(|l| l.trim().strip_prefix("CPUSchedulingPriority="))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{unit} has no CPUSchedulingPriority="))
    }

    #[test]
    fn as_deployed_priorities_are_the_units_and_the_sim_runs_below_them() {
        for (p, unit) in [
            (Proc::Daemon, "lightseekd.service"),
            (Proc::MotorBridge, "lightseek-motor-bridge.service"),
            (Proc::SensorDriver, "lightseek-sensor-driver.service"),
        ] {
            assert_eq!(p.fifo_priority(), unit_priority(unit), "{}", p.binary());
            assert!(Proc::Sim.fifo_priority() < p.fifo_priority());
        }
    }
}
