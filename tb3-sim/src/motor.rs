//! The motor port: the bytes the host writes to the motor pty go to the emulated device
//! ([`lightseek_emu::MotorBus`]: parser, device, reply faults), and its replies go back
//! through a send queue, with the time each wheel-command write arrived.

use lightseek_emu::port::BusStats;
use lightseek_emu::{EmuError, MotorBus, MotorDevice, MotorFaults};
use lightseek_runtime::{monotonic_ns, sleep_until_ns};

use crate::outbox::Outbox;
use crate::pty::{PortLink, ReaderChange};

/// The emulated device, chosen at startup by the configured motor kind.
pub type Device = Box<dyn MotorDevice + Send>;

/// Bytes read from the pty per call.
const READ_CHUNK_LEN: usize = 512;
/// Command arrivals kept between two [`MotorPort::take_command_arrivals`].
const MAX_ARRIVALS: usize = 64;

/// Counters of the motor port.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MotorStats {
    /// Instruction packets handled.
    pub packets: u64,
    /// Instructions the device could not answer (counted and logged, never fatal).
    pub device_errors: u64,
    /// Replies dropped because the pty was full.
    pub replies_dropped: u64,
}

/// The motor port and the device behind it.
pub struct MotorPort {
    link: PortLink,
    bus: MotorBus<Device>,
    outbox: Outbox,
    replies_dropped: u64,
    /// When each wheel-command write was read, until [`Self::take_command_arrivals`].
    command_arrivals: Vec<u64>,
}

impl std::fmt::Debug for MotorPort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MotorPort")
            .field("kind", &self.bus.device().kind())
            .field("stats", &self.stats())
            .finish_non_exhaustive()
    }
}

impl MotorPort {
    /// `device` behind the pty of `link`.
    pub fn new(link: PortLink, device: Device) -> Self {
        Self {
            link,
            bus: MotorBus::new(device),
            outbox: Outbox::new(8192),
            replies_dropped: 0,
            command_arrivals: Vec::with_capacity(MAX_ARRIVALS),
        }
    }

    /// The device.
    pub fn device(&self) -> &Device {
        self.bus.device()
    }

    /// The device, to tick it or update its present values.
    pub fn device_mut(&mut self) -> &mut Device {
        self.bus.device_mut()
    }

    /// Counters so far.
    pub fn stats(&self) -> MotorStats {
        let BusStats { packets, device_errors } = self.bus.stats();
        MotorStats { packets, device_errors, replies_dropped: self.replies_dropped }
    }

    /// Packets received with a bad CRC.
    pub fn crc_errors(&self) -> u64 {
        self.bus.crc_errors()
    }

    /// Reads whatever the host sent, answers every instruction, writes the replies; returns
    /// the bytes read and the first instruction the device could not answer, if any (that
    /// instruction got no reply; the others were served).
    ///
    /// # Errors
    /// Reading or writing the pty failed.
    pub fn service(&mut self, now_ns: u64, faults: MotorFaults) -> std::io::Result<(usize, Option<EmuError>)> {
        if self.link.poll_reader() == ReaderChange::Disconnected {
            self.bus.reset();
            self.outbox.clear();
        }
        let Some(pty) = self.link.pty() else { return Ok((0, None)) };
        let mut input = [0u8; READ_CHUNK_LEN];
        let mut total = 0;
        let mut first_error = None;
        for _ in 0..4 {
            let n = pty.read_now(&mut input)?;
            if n == 0 {
                break;
            }
            total += n;
            let rx_ns = monotonic_ns();
            let Self { bus, outbox, replies_dropped, command_arrivals, .. } = self;
            let served = bus.receive(&input[..n], now_ns, faults, |exchange| {
                if exchange.command && command_arrivals.len() < MAX_ARRIVALS {
                    command_arrivals.push(rx_ns);
                }
                if !exchange.reply.is_empty() && !outbox.push(exchange.reply) {
                    *replies_dropped += 1;
                }
            });
            if let Err(e) = served {
                first_error.get_or_insert(e);
            }
        }
        self.outbox.flush(pty)?;
        Ok((total, first_error))
    }

    /// Waits until bytes arrive or `deadline_ns` passes; true if there are bytes.
    ///
    /// # Errors
    /// Polling the pty failed.
    pub fn wait_readable_until(&self, deadline_ns: u64) -> std::io::Result<bool> {
        let now_ns = monotonic_ns();
        if now_ns >= deadline_ns {
            return Ok(false);
        }
        match self.link.pty() {
            Some(pty) => pty.wait_readable(deadline_ns - now_ns),
            None => {
                sleep_until_ns(deadline_ns);
                Ok(false)
            }
        }
    }

    /// CLOCK_MONOTONIC of each wheel-command write read since the last call, oldest first.
    pub fn take_command_arrivals(&mut self) -> std::vec::Drain<'_, u64> {
        self.command_arrivals.drain(..)
    }
}
