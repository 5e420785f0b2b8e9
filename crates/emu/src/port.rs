//! The motor device's end of the serial line, without the line: the bytes the host wrote go
//! through the Dynamixel parser to the device, and its status replies come back through the
//! fault model. tb3-sim puts a pseudo-terminal around it, the bridge tests a test thread.

use lightseek_dxl::{InstructionPacket, Packet, Parser};

use crate::device::MotorDevice;
use crate::error::EmuError;
use crate::faults::MotorFaults;

/// Largest reply burst one instruction produces (a Sync Read of two 172-byte blocks fits).
pub const REPLY_BUF_LEN: usize = 1024;
/// Bytes of a partial instruction the parser holds.
pub const PARSER_LEN: usize = 1024;

/// One instruction packet the device handled, and what goes back to the host.
#[derive(Debug)]
pub struct Exchange<'a> {
    /// The instruction as received.
    pub packet: &'a InstructionPacket<'a>,
    /// It wrote the wheel command (for command-arrival timing).
    pub command: bool,
    /// The bytes to send back after the faults (empty: nothing to send).
    pub reply: &'a [u8],
}

/// Counters of the bus.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BusStats {
    /// Instruction packets handled.
    pub packets: u64,
    /// Instructions the device could not answer ([`EmuError`]); they get no reply.
    pub device_errors: u64,
}

/// A motor device behind its parser.
#[derive(Debug, Clone)]
pub struct MotorBus<D> {
    parser: Parser<PARSER_LEN>,
    device: D,
    stats: BusStats,
}

impl<D: MotorDevice> MotorBus<D> {
    /// The device, with nothing received yet.
    pub fn new(device: D) -> Self {
        Self { parser: Parser::new(), device, stats: BusStats::default() }
    }

    /// The device.
    pub fn device(&self) -> &D {
        &self.device
    }

    /// The device, to tick it or update its present values.
    pub fn device_mut(&mut self) -> &mut D {
        &mut self.device
    }

    /// Counters so far.
    pub fn stats(&self) -> BusStats {
        self.stats
    }

    /// Packets received with a bad CRC.
    pub fn crc_errors(&self) -> u64 {
        self.parser.stats().bad_crc
    }

    /// The host closed the line: a half-received packet is dropped.
    pub fn reset(&mut self) {
        self.parser.reset();
    }

    /// Feeds what the host wrote at `now_ns`; `on` sees each handled instruction with its
    /// (spoiled) reply, in order.
    ///
    /// # Errors
    /// The first [`EmuError`] among the instructions (each later one is still handled;
    /// all are counted in [`BusStats::device_errors`]).
    pub fn receive(
        &mut self,
        bytes: &[u8],
        now_ns: u64,
        faults: MotorFaults,
        mut on: impl FnMut(Exchange<'_>),
    ) -> Result<(), EmuError> {
        let mut reply = [0u8; REPLY_BUF_LEN];
        let mut sent = [0u8; REPLY_BUF_LEN];
        let mut first_error = None;
        let Self { parser, device, stats } = self;
        parser.push_slice(bytes, |packet| {
            let Packet::Instruction(packet) = packet else { return };
            stats.packets += 1;
            let answered = device.handle(&packet, now_ns, &mut reply).and_then(|handled| {
                let n = faults.apply(&reply[..handled.reply_len], &mut sent)?;
                Ok((handled, n))
            });
            match answered {
                Ok((handled, n)) => {
                    let command = handled.written.is_some_and(|w| device.is_command(w));
                    on(Exchange { packet: &packet, command, reply: &sent[..n] });
                }
                Err(e) => {
                    stats.device_errors += 1;
                    first_error.get_or_insert(e);
                    on(Exchange { packet: &packet, command: false, reply: &[] });
                }
            }
        });
        first_error.map_or(Ok(()), Err)
    }
}
