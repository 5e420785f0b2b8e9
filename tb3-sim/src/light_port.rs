//! The light port: the fake sensor's lines through a send queue onto its pty, dropped (and
//! counted) while nobody has the port open, plus the unplug/replug fault.

use std::collections::VecDeque;

use lightseek_emu::sensor::{Emitted, FakeSensor, LightFaults, MAX_OUTPUT_LEN};
use lightseek_runtime::monotonic_ns;

use crate::outbox::Outbox;
use crate::pty::{PortLink, PtyError, ReaderChange};

/// Lines whose write time is tracked at once.
const MAX_TRACKED: usize = 64;

/// Counters of the light port.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LightStats {
    /// Lines (and garbage bursts) queued for a reader.
    pub lines_sent: u64,
    /// Lines dropped: no reader, the pty was full, or the reading had no line form (a
    /// non-finite value outside a `nan` fault).
    pub lines_dropped: u64,
    /// Boot banners sent.
    pub banners: u64,
}

/// The port and the device behind it.
#[derive(Debug)]
pub struct LightPort {
    link: PortLink,
    outbox: Outbox,
    sensor: FakeSensor,
    stats: LightStats,
    /// `device_seq` of lines queued and not yet fully written, oldest first.
    unwritten: VecDeque<u32>,
    /// `(device_seq, t_ns)` of lines fully written, until [`LightPort::take_written`].
    written: Vec<(u32, u64)>,
}

impl LightPort {
    /// Wraps a created port; the device boots now and its banner is queued.
    pub fn new(link: PortLink, sensor: FakeSensor) -> Self {
        let mut port = Self {
            link,
            outbox: Outbox::new(4096),
            sensor,
            stats: LightStats::default(),
            unwritten: VecDeque::with_capacity(MAX_TRACKED),
            written: Vec::with_capacity(MAX_TRACKED),
        };
        port.queue_banner();
        port
    }

    /// Counters so far.
    pub fn stats(&self) -> LightStats {
        self.stats
    }

    /// The emulated board.
    pub fn sensor(&self) -> &FakeSensor {
        &self.sensor
    }

    fn queue_banner(&mut self) {
        let mut buf = [0u8; MAX_OUTPUT_LEN];
        match self.sensor.banner(&mut buf) {
            Ok(n) if self.outbox.push(&buf[..n]) => self.stats.banners += 1,
            Ok(_) => {}
            // The rate was validated with the scenario; a banner that cannot be formatted
            // is reported once per boot instead of sent half-made.
            Err(e) => tracing::warn!("light sensor boot banner not sent: {e}"),
        }
    }

    /// Board reset: banner, then seq and clock from 0. While unplugged the board is off:
    /// nothing happens (the replug boots it).
    pub fn reboot(&mut self, t_s: f64) {
        if !self.link.plugged() {
            return;
        }
        self.sensor.reboot(t_s);
        self.queue_banner();
    }

    /// One reading of the world's sensor.
    pub fn on_reading(&mut self, t_s: f64, value: f64, faults: LightFaults) {
        let mut buf = [0u8; MAX_OUTPUT_LEN];
        let seq = self.sensor.next_seq();
        let n = match self.sensor.emit(t_s, value, faults, &mut buf) {
            Ok(Emitted::Bytes(n)) => n,
            Ok(Emitted::Nothing) => return,
            Err(_) => {
                self.stats.lines_dropped += 1;
                return;
            }
        };
        if self.link.reader() && self.outbox.push(&buf[..n]) {
            self.stats.lines_sent += 1;
            // A line (not a garbage burst) went out with this seq: remember it until its
            // bytes are in the pty.
            if !faults.garbage {
                if self.unwritten.len() == MAX_TRACKED {
                    self.unwritten.pop_front();
                }
                self.unwritten.push_back(seq);
            }
        } else {
            self.stats.lines_dropped += 1;
        }
    }

    /// Writes what is queued; tracks the reader coming and going.
    pub fn service(&mut self) -> std::io::Result<()> {
        if self.link.poll_reader() == ReaderChange::Disconnected {
            self.clear_queue();
        }
        if let Some(pty) = self.link.pty() {
            self.outbox.flush(pty)?;
            if self.outbox.is_empty() && !self.unwritten.is_empty() {
                let t_ns = monotonic_ns();
                for seq in self.unwritten.drain(..) {
                    if self.written.len() < MAX_TRACKED {
                        self.written.push((seq, t_ns));
                    }
                }
            }
        }
        Ok(())
    }

    /// `(device_seq, t_ns)` of each line fully written since the last call, oldest first.
    pub fn take_written(&mut self) -> std::vec::Drain<'_, (u32, u64)> {
        self.written.drain(..)
    }

    fn clear_queue(&mut self) {
        self.outbox.clear();
        self.unwritten.clear();
    }

    /// True unless a `disconnect` fault has the port unplugged.
    pub fn plugged(&self) -> bool {
        self.link.plugged()
    }

    /// Closes the pty and removes the symlink.
    pub fn unplug(&mut self) {
        self.link.unplug();
        self.clear_queue();
    }

    /// A new pty behind the symlink; the board powers up again (banner, seq 0).
    pub fn replug(&mut self, t_s: f64) -> Result<(), PtyError> {
        self.link.replug()?;
        self.reboot(t_s);
        Ok(())
    }
}
