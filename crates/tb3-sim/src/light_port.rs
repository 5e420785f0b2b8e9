//! The light port: the fake sensor's lines (or the emulated board's UART bytes) through a
//! send queue onto its link, dropped (and counted) while nobody has the port open, plus the
//! unplug/replug fault. Sans-IO: the link, the board and the clock are the caller's ports.

use std::collections::VecDeque;

use lightseek_emu::sensor::{Emitted, FakeSensor, LightFaults, MAX_OUTPUT_LEN};

use crate::link::{LinkState, ReaderChange, SensorBoard, SerialLink};
use crate::outbox::Outbox;
use crate::ports::WorldPorts;

/// Lines whose write time is tracked at once.
const MAX_TRACKED: usize = 64;

/// Counters of the light port.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LightStats {
    /// Lines (and garbage bursts) queued for a reader.
    pub lines_sent: u64,
    /// Lines dropped: no reader, the link was full, or the reading had no line form (a
    /// non-finite value outside a `nan` fault).
    pub lines_dropped: u64,
    /// Boot banners sent.
    pub banners: u64,
}

/// What writes the port's bytes.
#[derive(Debug)]
enum Device {
    /// The fake sensor: one formatted line per world reading.
    Fake(Box<FakeSensor>),
    /// The emulated board (the ports' [`SensorBoard`]) running a shipped sketch; the world
    /// only gives it light.
    Board(BoardState),
}

/// The faults the emulated board is in, and the garbage bytes' generator.
#[derive(Debug)]
struct BoardState {
    silent: bool,
    frozen: bool,
    rng: u64,
}

/// The port and the device behind it.
#[derive(Debug)]
pub(crate) struct LightPort {
    link: LinkState,
    outbox: Outbox,
    device: Device,
    stats: LightStats,
    /// `device_seq` of lines queued and not yet fully written, oldest first, with the queue
    /// position (bytes ever queued) of each line's last byte.
    unwritten: VecDeque<(u32, u64)>,
    /// Bytes ever queued, and ever written (or dropped with the queue): a line is written
    /// once `bytes_out` reaches its end, even while later bytes still wait.
    bytes_queued: u64,
    bytes_out: u64,
    /// `(device_seq, t_ns)` of lines fully written, until [`LightPort::take_written`].
    written: Vec<(u32, u64)>,
}

impl LightPort {
    fn with_device(device: Device) -> Self {
        Self {
            link: LinkState::new(),
            outbox: Outbox::new(4096),
            device,
            stats: LightStats::default(),
            unwritten: VecDeque::with_capacity(MAX_TRACKED),
            bytes_queued: 0,
            bytes_out: 0,
            written: Vec::with_capacity(MAX_TRACKED),
        }
    }

    /// The fake sensor on a plugged link; it boots now and its banner is queued.
    pub(crate) fn new(sensor: FakeSensor) -> Self {
        let mut port = Self::with_device(Device::Fake(Box::new(sensor)));
        port.queue_banner();
        port
    }

    /// The emulated board (already running) on a plugged link; `garbage_seed` (odd) seeds
    /// the `garbage` fault's bytes.
    pub(crate) fn board(garbage_seed: u64) -> Self {
        Self::with_device(Device::Board(BoardState { silent: false, frozen: false, rng: garbage_seed | 1 }))
    }

    /// Counters so far.
    pub(crate) fn stats(&self) -> LightStats {
        self.stats
    }

    /// The light at the sensor point after each world step (only the emulated board uses
    /// it; the fake formats the world's readings).
    pub(crate) fn on_world_light<P: WorldPorts>(
        &mut self,
        ports: &mut P,
        light: impl FnOnce() -> f64,
    ) -> Result<(), P::Error> {
        if let Device::Board(_) = &self.device
            && let Some(board) = ports.board()
        {
            board.set_light(light())?;
        }
        Ok(())
    }

    fn queue_banner(&mut self) {
        let Device::Fake(sensor) = &mut self.device else {
            return;
        };
        let mut buf = [0u8; MAX_OUTPUT_LEN];
        match sensor.banner(&mut buf) {
            Ok(n) if self.queue(&buf[..n]) => self.stats.banners += 1,
            Ok(_) => {}
            // The rate was validated with the scenario; a banner that cannot be formatted
            // is reported once per boot instead of sent half-made.
            Err(e) => tracing::warn!("light sensor boot banner not sent: {e}"),
        }
    }

    /// Board reset: banner, then seq and clock from 0. While unplugged the board is off:
    /// nothing happens (the replug boots it).
    pub(crate) fn reboot<P: WorldPorts>(&mut self, t_s: f64, ports: &mut P) -> Result<(), P::Error> {
        if !self.link.plugged() {
            return Ok(());
        }
        match &mut self.device {
            Device::Fake(sensor) => sensor.reboot(t_s),
            Device::Board(_) => {
                if let Some(board) = ports.board() {
                    board.reset()?;
                }
            }
        }
        self.queue_banner();
        Ok(())
    }

    /// One reading of the world's sensor (the emulated board: the faults in force now).
    pub(crate) fn on_reading<P: WorldPorts>(
        &mut self,
        t_s: f64,
        value: f64,
        faults: LightFaults,
        ports: &mut P,
    ) -> Result<(), P::Error> {
        let sensor = match &mut self.device {
            Device::Fake(sensor) => sensor,
            Device::Board(b) => {
                if let Some(board) = ports.board() {
                    board_faults(b, faults, board)?;
                }
                if faults.garbage {
                    self.queue_garbage();
                }
                return Ok(());
            }
        };
        let mut buf = [0u8; MAX_OUTPUT_LEN];
        let seq = sensor.next_seq();
        let n = match sensor.emit(t_s, value, faults, &mut buf) {
            Ok(Emitted::Bytes(n)) => n,
            Ok(Emitted::Nothing) => return Ok(()),
            Err(_) => {
                self.stats.lines_dropped += 1;
                return Ok(());
            }
        };
        if self.link.reader() && self.queue(&buf[..n]) {
            self.stats.lines_sent += 1;
            // A line (not a garbage burst) went out with this seq: remember it until its
            // bytes are on the link.
            if !faults.garbage {
                if self.unwritten.len() == MAX_TRACKED {
                    self.unwritten.pop_front();
                }
                self.unwritten.push_back((seq, self.bytes_queued));
            }
        } else {
            self.stats.lines_dropped += 1;
        }
        Ok(())
    }

    /// Line noise on the link (a `garbage` fault): random printable bytes without `$`.
    fn queue_garbage(&mut self) {
        let Device::Board(b) = &mut self.device else {
            return;
        };
        let mut buf = [0u8; 24];
        for byte in &mut buf {
            b.rng ^= b.rng << 13;
            b.rng ^= b.rng >> 7;
            b.rng ^= b.rng << 17;
            *byte = b"ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789,.*"[(b.rng % 39) as usize];
        }
        if self.link.reader() && self.queue(&buf) {
            self.stats.lines_sent += 1;
        } else {
            self.stats.lines_dropped += 1;
        }
    }

    /// Moves the emulated board's UART bytes into the send queue (while a reader has the
    /// port; a USB-serial link drops what nobody reads).
    fn pump_board<P: WorldPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        let Device::Board(_) = &self.device else {
            return Ok(());
        };
        let Some(board) = ports.board() else { return Ok(()) };
        let mut buf = [0u8; 1024];
        loop {
            let n = board.read_uart(&mut buf)?;
            if n == 0 {
                return Ok(());
            }
            let chunk = buf.get(..n).unwrap_or(&buf);
            let lines = chunk.iter().filter(|c| **c == b'\n').count() as u64;
            if self.link.reader() && self.queue(chunk) {
                self.stats.lines_sent += lines;
            } else {
                self.stats.lines_dropped += lines;
            }
        }
    }

    /// Writes what is queued; tracks the reader coming and going.
    pub(crate) fn service<P: WorldPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        if self.link.poll_reader(ports.light()) == ReaderChange::Disconnected {
            self.clear_queue();
        }
        self.pump_board(ports)?;
        if self.link.plugged() {
            // Stamped before the write: a reader may have the bytes before this thread gets the
            // CPU back, never before the write began.
            let t_ns = ports.now_ns();
            let light = ports.light();
            self.bytes_out += self.outbox.flush_to(|bytes| light.write(bytes))? as u64;
            while let Some(&(seq, end)) = self.unwritten.front()
                && end <= self.bytes_out
            {
                self.unwritten.pop_front();
                if self.written.len() < MAX_TRACKED {
                    self.written.push((seq, t_ns));
                }
            }
        }
        Ok(())
    }

    /// `(device_seq, t_ns)` of each line fully written since the last call, oldest first;
    /// `t_ns` is when the write that completed the line began.
    pub(crate) fn take_written(&mut self) -> std::vec::Drain<'_, (u32, u64)> {
        self.written.drain(..)
    }

    /// Queues `bytes` whole (false: dropped whole, the queue is full).
    fn queue(&mut self, bytes: &[u8]) -> bool {
        let queued = self.outbox.push(bytes);
        if queued {
            self.bytes_queued += bytes.len() as u64;
        }
        queued
    }

    fn clear_queue(&mut self) {
        self.outbox.clear();
        self.bytes_out = self.bytes_queued;
        self.unwritten.clear();
    }

    /// True unless a `disconnect` fault has the port unplugged.
    pub(crate) fn plugged(&self) -> bool {
        self.link.plugged()
    }

    /// Pulls the link (the emulated board loses its USB power).
    pub(crate) fn unplug<P: WorldPorts>(&mut self, ports: &mut P) -> Result<(), P::Error> {
        self.link.unplug(ports.light());
        self.clear_queue();
        if let Device::Board(_) = &self.device
            && let Some(board) = ports.board()
        {
            board.power(false)?;
        }
        Ok(())
    }

    /// A new link behind the same path; the board powers up again (banner, seq 0).
    pub(crate) fn replug<P: WorldPorts>(&mut self, t_s: f64, ports: &mut P) -> Result<(), P::Error> {
        self.link.replug(ports.light())?;
        if let Device::Board(_) = &self.device {
            if let Some(board) = ports.board() {
                board.power(true)?;
            }
            return Ok(());
        }
        self.reboot(t_s, ports)
    }
}

/// The faults that belong to the board: `drop` (the sensor stops answering on its bus: the
/// sketch sends LUXERR), `freeze` (the sensor stuck, its value held). `nan` cannot come out of the
/// sketches' integer formatting and is not applied.
fn board_faults<E: std::fmt::Display>(
    b: &mut BoardState,
    faults: LightFaults,
    board: &mut dyn SensorBoard<Error = E>,
) -> Result<(), E> {
    if faults.drop != b.silent {
        b.silent = faults.drop;
        board.sensor_silent(b.silent)?;
    }
    if faults.freeze != b.frozen {
        b.frozen = faults.freeze;
        board.freeze(b.frozen)?;
    }
    Ok(())
}
