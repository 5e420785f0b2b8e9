//! The world loop's real host: it opens the ptys, the bus, the logs and (with a firmware
//! sensor) the emulated board, implements [`WorldPorts`] on them, and drives
//! [`WorldNode`] on CLOCK_MONOTONIC: after each poll it waits as the node asks, for the
//! deadline or, between steps, for the motor pty to be readable (so the device answers
//! within microseconds). Nothing in the loop blocks longer than that wait: its files are
//! written on a thread of their own (`log_writer`).

use std::path::Path;

use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::payload::GroundTruth;
use lightseek_bus::{BusPrefix, Health, Ipc, ProcessKind, ServiceNames, TopicPublisher, create_node};
use lightseek_runtime::{Exit, ExitReason, Shutdown, Systemd, Wake, monotonic_ns, sleep_until_ns};
use tracing::{info, warn};

use lightseek_emu::EmuError;

use crate::config::{Config, SensorSource};
use crate::firmware_board::{BoardFiles, FirmwareBoard, SensorNoise};
use crate::link::{SensorBoard, SerialLink};
use crate::log_writer::{FileError, LogWriter};
use crate::node::{LightSource, RunSummary, WorldError, WorldNode, WorldPoll, WorldPorts, WorldSettings};
use crate::pty::{PortLink, Pty, PtyError, check_replaceable};
use crate::scenario::ScenarioError;
use crate::timing::{TimingLog, TimingLogError};
use crate::truth::{CsvError, TruthCsv};

/// Why the simulator could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The preset cannot drive the simulator.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A pty or its symlink.
    #[error(transparent)]
    Port(#[from] PtyError),
    /// The ground-truth CSV.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// The timing log.
    #[error(transparent)]
    Timing(#[from] TimingLogError),
    /// The log writer thread could not start or stopped.
    #[error("log writer: {0}")]
    Logs(String),
    /// The emulated motor device (a bug: its control table refused its own item).
    #[error("motor emulator: {0}")]
    Emu(#[from] EmuError),
    /// Opening or publishing on the bus.
    #[error("bus: {0}")]
    Bus(String),
    /// Reading or writing a pty.
    #[error("pty I/O on {port}: {source}")]
    Io {
        /// `light` or `motor`.
        port: &'static str,
        /// What the pty said.
        source: std::io::Error,
    },
}

impl ExitReason for RunError {
    /// The process exit code for this error.
    fn exit(&self) -> Exit {
        match self {
            RunError::Scenario(_)
            | RunError::Csv(_)
            | RunError::Timing(_)
            | RunError::Port(PtyError::NotASymlink { .. }) => Exit::Config,
            RunError::Logs(_) => Exit::Fault,
            RunError::Port(_) | RunError::Io { .. } => Exit::Device,
            RunError::Bus(_) => Exit::Bus,
            RunError::Emu(_) => Exit::Fault,
        }
    }
}

impl From<FileError> for RunError {
    fn from(e: FileError) -> Self {
        match e {
            FileError::Csv(e) => RunError::Csv(e),
            FileError::Timing(e) => RunError::Timing(e),
            FileError::Thread(e) => RunError::Logs(e),
        }
    }
}

impl From<WorldError<RunError>> for RunError {
    fn from(e: WorldError<RunError>) -> Self {
        match e {
            WorldError::Ports(e) => e,
            WorldError::Emu(e) => RunError::Emu(e),
        }
    }
}

struct Bus {
    _node: Node<Ipc>,
    truth: TopicPublisher<GroundTruth>,
    health: TopicPublisher<Health>,
    errors: u64,
}

impl Bus {
    fn open(prefix: &BusPrefix) -> Result<Self, RunError> {
        let names = ServiceNames::from_prefix(prefix).map_err(|e| RunError::Bus(e.to_string()))?;
        let node = create_node("tb3-sim", SignalHandlingMode::Disabled).map_err(|e| RunError::Bus(e.to_string()))?;
        let truth = TopicPublisher::open(&node, names.ground_truth()).map_err(|e| RunError::Bus(e.to_string()))?;
        let health =
            TopicPublisher::open(&node, names.health(ProcessKind::Sim)).map_err(|e| RunError::Bus(e.to_string()))?;
        Ok(Self { _node: node, truth, health, errors: 0 })
    }

    fn note<E: std::fmt::Display>(&mut self, result: Result<u64, E>) {
        if let Err(e) = result {
            if self.errors == 0 {
                warn!("bus publish failed (further failures only counted): {e}");
            }
            self.errors += 1;
        }
    }
}

/// A port's pty as the node's [`SerialLink`]; its errors name the port.
struct PtyLink {
    link: PortLink,
    port: &'static str,
    /// Bytes read since the host last cleared it (one poll).
    read: usize,
}

impl PtyLink {
    fn io(&self, source: std::io::Error) -> RunError {
        RunError::Io { port: self.port, source }
    }

    /// Waits until bytes arrive or `deadline_ns` passes; true if there are bytes.
    fn wait_readable_until(&self, deadline_ns: u64) -> Result<bool, RunError> {
        let now_ns = monotonic_ns();
        if now_ns >= deadline_ns {
            return Ok(false);
        }
        match self.link.pty() {
            Some(pty) => pty.wait_readable(deadline_ns - now_ns).map_err(|e| self.io(e)),
            None => {
                sleep_until_ns(deadline_ns);
                Ok(false)
            }
        }
    }
}

impl SerialLink for PtyLink {
    type Error = RunError;

    fn host_present(&mut self) -> bool {
        self.link.pty().is_some_and(Pty::reader_present)
    }

    fn discard(&mut self) {
        if let Some(pty) = self.link.pty() {
            pty.discard_buffered();
        }
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<usize, RunError> {
        let Some(pty) = self.link.pty() else { return Ok(0) };
        let n = pty.read_now(buf).map_err(|e| self.io(e))?;
        self.read += n;
        Ok(n)
    }

    fn write(&mut self, bytes: &[u8]) -> Result<usize, RunError> {
        let Some(pty) = self.link.pty() else { return Ok(0) };
        pty.write_now(bytes).map_err(|e| self.io(e))
    }

    fn unplug(&mut self) {
        self.link.unplug();
    }

    fn replug(&mut self) -> Result<(), RunError> {
        Ok(self.link.replug()?)
    }
}

/// The `avr-board` child as the node's [`SensorBoard`]; its failures are the light port's.
struct Board(FirmwareBoard);

fn board_io(e: crate::firmware_board::BoardError) -> RunError {
    RunError::Io { port: "light", source: std::io::Error::other(e) }
}

impl SensorBoard for Board {
    type Error = RunError;

    fn set_light(&mut self, lux: f64) -> Result<(), RunError> {
        self.0.set_light(lux).map_err(board_io)
    }

    fn reset(&mut self) -> Result<(), RunError> {
        self.0.reset().map_err(board_io)
    }

    fn power(&mut self, on: bool) -> Result<(), RunError> {
        self.0.power(on).map_err(board_io)
    }

    fn sensor_silent(&mut self, silent: bool) -> Result<(), RunError> {
        self.0.sensor_silent(silent).map_err(board_io)
    }

    fn freeze(&mut self, frozen: bool) -> Result<(), RunError> {
        self.0.freeze(frozen).map_err(board_io)
    }

    fn read_uart(&mut self, buf: &mut [u8]) -> Result<usize, RunError> {
        self.0.read_uart(buf).map_err(board_io)
    }
}

/// Everything the node talks to in the binary.
struct HostPorts {
    light: PtyLink,
    motor: PtyLink,
    board: Option<Board>,
    bus: Bus,
    /// The truth CSV and the timing log, written off the loop's thread.
    logs: LogWriter,
    systemd: Systemd,
}

impl WorldPorts for HostPorts {
    type Error = RunError;
    type Light = PtyLink;
    type Motor = PtyLink;

    fn light(&mut self) -> &mut PtyLink {
        &mut self.light
    }

    fn motor(&mut self) -> &mut PtyLink {
        &mut self.motor
    }

    fn board(&mut self) -> Option<&mut dyn SensorBoard<Error = RunError>> {
        self.board.as_mut().map(|b| b as &mut dyn SensorBoard<Error = RunError>)
    }

    fn now_ns(&mut self) -> u64 {
        monotonic_ns()
    }

    fn send_truth(&mut self, row: &GroundTruth) -> Result<(), RunError> {
        self.logs.truth(row)?;
        self.bus.note(self.bus.truth.send(*row));
        Ok(())
    }

    fn send_health(&mut self, health: &Health) -> Result<(), RunError> {
        self.bus.note(self.bus.health.send(*health));
        Ok(())
    }

    fn line_written(&mut self, device_seq: u32, t_ns: u64) -> Result<(), RunError> {
        Ok(self.logs.line_written(device_seq, t_ns)?)
    }

    fn command_received(&mut self, t_ns: u64) -> Result<(), RunError> {
        Ok(self.logs.command_received(t_ns)?)
    }

    fn flush_logs(&mut self) -> Result<(), RunError> {
        Ok(self.logs.flush()?)
    }

    fn keep_alive(&mut self) {
        self.systemd.keep_alive();
    }
}

impl HostPorts {
    /// Waits as the node asked. Between steps that is the motor pty becoming readable, or
    /// the deadline; a pty that said readable but had nothing to read (its host just closed
    /// it) is slept past instead, so the loop does not spin on the hang-up.
    fn wait(&mut self, wake: Wake, woke_on_input: &mut bool) -> Result<(), RunError> {
        let hung_up = *woke_on_input && self.motor.read == 0;
        self.motor.read = 0;
        *woke_on_input = false;
        if wake.on_input && !hung_up {
            *woke_on_input = self.motor.wait_readable_until(wake.at_ns)?;
        } else {
            sleep_until_ns(wake.at_ns);
        }
        Ok(())
    }
}

/// The emulated board, if `config.sensor` is a firmware sketch: started now, seeing `lux`.
fn open_board(config: &Config, lux: f64) -> std::io::Result<Option<FirmwareBoard>> {
    let SensorSource::Firmware(sketch) = config.sensor else {
        return Ok(None);
    };
    let files = BoardFiles::in_dir(&config.firmware_dir, sketch, config.firmware_elf.as_deref());
    // The chip sees the world's light with the noise the preset gives its sensor (a
    // real lamp and chip are never bit-steady; the fake gets the same from the world).
    let model = lightseek_sim::Preset::load(&config.preset).map_err(std::io::Error::other)?.world.sensor;
    let noise = SensorNoise { rel: model.noise_rel, abs_lx: model.noise_abs, seed: config.seed.unwrap_or(model.seed) };
    let board = FirmwareBoard::spawn(&files, lux, noise).map_err(std::io::Error::other)?;
    info!(harness = %files.harness.display(), elf = %files.elf.display(), "emulated sensor board running");
    Ok(Some(board))
}

fn pty_link(path: &Path, port: &'static str) -> Result<PtyLink, RunError> {
    Ok(PtyLink { link: PortLink::create(path)?, port, read: 0 })
}

/// Runs until `shutdown` is requested or the configured duration has passed.
pub(crate) fn run(config: &Config, shutdown: &Shutdown) -> Result<RunSummary, RunError> {
    let settings = WorldSettings::from_config(config)?;
    check_replaceable(&config.light_port)?;
    check_replaceable(&config.motor_port)?;
    let csv = config.truth_csv.as_deref().map(TruthCsv::create).transpose()?;
    let timing = config.timing_log.as_deref().map(TimingLog::create).transpose()?;
    let logs = LogWriter::start(csv, timing)?;
    let bus = Bus::open(&config.prefix)?;

    let start_ns = monotonic_ns();
    let light = pty_link(&config.light_port, "light")?;
    let motor = pty_link(&config.motor_port, "motor")?;
    let board = match settings.light {
        LightSource::Board { .. } => open_board(config, settings.world.ground_truth().true_light)
            .map_err(|source| RunError::Io { port: "light", source })?
            .map(Board),
        LightSource::Fake(_) => None,
    };
    let mut node = WorldNode::new(settings, start_ns)?;
    let mut ports = HostPorts { light, motor, board, bus, logs, systemd: Systemd::from_env() };

    node.start(&mut ports)?;
    ports.systemd.ready();
    info!(
        light = %config.light_port.display(),
        motor = %config.motor_port.display(),
        kind = ?config.motor,
        preset = %config.preset,
        "tb3-sim running"
    );

    let mut woke_on_input = false;
    loop {
        if shutdown.requested() {
            node.request_stop();
        }
        match node.poll(monotonic_ns(), &mut ports)? {
            WorldPoll::Done => break,
            WorldPoll::Wait(wake) => ports.wait(wake, &mut woke_on_input)?,
        }
    }

    ports.systemd.stopping();
    let summary = node.stop(monotonic_ns(), &mut ports)?;
    ports.logs.finish()?;
    let counters = summary.counters;
    info!(
        steps = counters.world_steps,
        lines_sent = counters.sensor_lines_sent,
        lines_dropped = summary.lines_dropped,
        dxl_packets = counters.dxl_packets,
        dxl_unanswered = node.motor_stats().device_errors,
        watchdog_zeroings = counters.heartbeat_timeouts,
        faults = counters.faults_injected,
        overruns = summary.overruns,
        bus_errors = ports.bus.errors,
        log_entries_dropped = ports.logs.dropped(),
        "tb3-sim stopped"
    );
    Ok(summary)
}
