//! The motor port: the bytes the host writes to the motor link go to the emulated device
//! ([`lightseek_emu::MotorBus`]: parser, device, reply faults), and its replies go back
//! through a send queue, with the time each wheel-command write arrived. Sans-IO: the link
//! and the clock are the caller's ports.

use lightseek_emu::port::BusStats;
use lightseek_emu::{EmuError, MotorBus, MotorDevice, MotorFaults};

use crate::link::{LinkState, ReaderChange, SerialLink};
use crate::outbox::Outbox;
use crate::ports::WorldPorts;

/// The emulated device, chosen at startup by the configured motor kind.
pub(crate) type Device = Box<dyn MotorDevice + Send>;

/// Bytes read from the link per call.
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
    /// Replies dropped because the send queue was full.
    pub replies_dropped: u64,
}

/// The motor port and the device behind it.
pub(crate) struct MotorPort {
    link: LinkState,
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
    /// `device` behind a plugged link.
    pub(crate) fn new(device: Device) -> Self {
        Self {
            link: LinkState::new(),
            bus: MotorBus::new(device),
            outbox: Outbox::new(8192),
            replies_dropped: 0,
            command_arrivals: Vec::with_capacity(MAX_ARRIVALS),
        }
    }

    /// The device.
    pub(crate) fn device(&self) -> &Device {
        self.bus.device()
    }

    /// The device, to tick it or update its present values.
    pub(crate) fn device_mut(&mut self) -> &mut Device {
        self.bus.device_mut()
    }

    /// Counters so far.
    pub(crate) fn stats(&self) -> MotorStats {
        let BusStats { packets, device_errors } = self.bus.stats();
        MotorStats { packets, device_errors, replies_dropped: self.replies_dropped }
    }

    /// Packets received with a bad CRC.
    pub(crate) fn crc_errors(&self) -> u64 {
        self.bus.crc_errors()
    }

    /// Reads whatever the host sent (up to four chunks), answers every instruction as
    /// received at `now_ns`, writes the replies; returns the bytes read and the first
    /// instruction the device could not answer, if any (that instruction got no reply; the
    /// others were served). A wheel-command write's arrival is stamped with the ports'
    /// clock right after its read.
    ///
    /// # Errors
    /// Reading or writing the link failed.
    pub(crate) fn service<P: WorldPorts>(
        &mut self,
        now_ns: u64,
        faults: MotorFaults,
        ports: &mut P,
    ) -> Result<(usize, Option<EmuError>), P::Error> {
        if self.link.poll_reader(ports.motor()) == ReaderChange::Disconnected {
            self.bus.reset();
            self.outbox.clear();
        }
        if !self.link.plugged() {
            return Ok((0, None));
        }
        let mut input = [0u8; READ_CHUNK_LEN];
        let mut total = 0;
        let mut first_error = None;
        for _ in 0..4 {
            let n = ports.motor().read(&mut input)?.min(READ_CHUNK_LEN);
            if n == 0 {
                break;
            }
            total += n;
            let rx_ns = ports.now_ns();
            let Self { bus, outbox, replies_dropped, command_arrivals, .. } = self;
            let served = bus.receive(input.get(..n).unwrap_or(&input), now_ns, faults, |exchange| {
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
        let motor = ports.motor();
        self.outbox.flush_to(|bytes| motor.write(bytes))?;
        Ok((total, first_error))
    }

    /// When each wheel-command write was read since the last call (the ports' clock), oldest
    /// first.
    pub(crate) fn take_command_arrivals(&mut self) -> std::vec::Drain<'_, u64> {
        self.command_arrivals.drain(..)
    }
}
