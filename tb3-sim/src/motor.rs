//! The motor port: bytes from the pty through the Dynamixel parser to the fake device, and
//! its status replies back, with the motor faults applied to the replies.

use lightseek_dxl::crc::crc16;
use lightseek_dxl::device::WrittenRange;
use lightseek_dxl::packet::{MAX_ID, Packet};
use lightseek_dxl::table::{opencr, xl430};
use lightseek_dxl::{Handled, Parser};
use lightseek_runtime::{monotonic_ns, sleep_until_ns};
use lightseek_world::Tb3Plant;

use crate::fake_opencr::FakeOpencr;
use crate::fake_xl430::FakeXl430Pair;
use crate::outbox::Outbox;
use crate::pty::{PortLink, ReaderChange};

/// A body velocity command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    pub linear_mps: f64,
    pub angular_radps: f64,
}

impl Twist {
    pub const ZERO: Twist = Twist { linear_mps: 0.0, angular_radps: 0.0 };
}

/// What the device is doing with the wheels, for the ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorTruth {
    /// The command in force after the device's clamping and watchdogs.
    pub command: Twist,
    /// A watchdog or torque-off holds the wheels at zero.
    pub zeroed: bool,
}

/// The emulated device. One per process, so the variants' size difference does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum MotorDevice {
    Opencr(FakeOpencr),
    Xl430(FakeXl430Pair),
}

impl MotorDevice {
    fn handle(
        &mut self,
        packet: &lightseek_dxl::InstructionPacket<'_>,
        now_ns: u64,
        out: &mut [u8],
    ) -> Result<Handled, lightseek_dxl::EncodeError> {
        match self {
            MotorDevice::Opencr(d) => {
                d.tick(now_ns);
                lightseek_dxl::handle(packet, core::slice::from_mut(d), out)
            }
            MotorDevice::Xl430(d) => d.handle(packet, now_ns, out),
        }
    }

    pub fn tick(&mut self, now_ns: u64) {
        match self {
            MotorDevice::Opencr(d) => d.tick(now_ns),
            MotorDevice::Xl430(d) => d.tick(now_ns),
        }
    }

    pub fn wheel_command_radps(&self) -> (f64, f64) {
        match self {
            MotorDevice::Opencr(d) => d.wheel_command_radps(),
            MotorDevice::Xl430(d) => d.wheel_command_radps(),
        }
    }

    pub fn truth(&self) -> MotorTruth {
        match self {
            MotorDevice::Opencr(d) => d.truth(),
            MotorDevice::Xl430(d) => d.truth(),
        }
    }

    pub fn update_present(&mut self, plant: &Tb3Plant) {
        match self {
            MotorDevice::Opencr(d) => d.update_present(plant),
            MotorDevice::Xl430(d) => d.update_present(plant),
        }
    }

    /// True if a host write of `range` sets the wheel command (OpenCR cmd_velocity, XL430
    /// goal velocity).
    pub fn is_command(&self, range: WrittenRange) -> bool {
        let item = match self {
            MotorDevice::Opencr(_) => opencr::CMD_VELOCITY_LINEAR_X,
            MotorDevice::Xl430(_) => xl430::GOAL_VELOCITY,
        };
        item.overlaps(range.address, usize::from(range.len))
    }

    /// Watchdog zeroings so far (OpenCR heartbeat or XL430 bus watchdog trips).
    pub fn watchdog_events(&self) -> u64 {
        match self {
            MotorDevice::Opencr(d) => d.heartbeat_timeouts(),
            MotorDevice::Xl430(d) => d.trips(),
        }
    }
}

/// How the replies are spoiled right now.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MotorFaults {
    pub bad_crc: bool,
    pub silent: bool,
    pub wrong_id: bool,
}

/// Largest reply burst one instruction produces (a Sync Read of two 172-byte blocks fits).
const REPLY_BUF_LEN: usize = 1024;
/// Bytes read from the pty per call.
const READ_CHUNK_LEN: usize = 512;
/// Command arrivals kept between two [`MotorPort::take_command_arrivals`].
const MAX_ARRIVALS: usize = 64;

/// Counters of the motor port.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MotorStats {
    /// Instruction packets handled.
    pub packets: u64,
    /// Replies dropped because the pty was full.
    pub replies_dropped: u64,
}

/// The motor port and the device behind it.
#[derive(Debug)]
pub struct MotorPort {
    link: PortLink,
    parser: Parser<1024>,
    outbox: Outbox,
    device: MotorDevice,
    stats: MotorStats,
    /// When each wheel-command write was read, until [`Self::take_command_arrivals`].
    command_arrivals: Vec<u64>,
}

impl MotorPort {
    pub fn new(link: PortLink, device: MotorDevice) -> Self {
        Self {
            link,
            parser: Parser::new(),
            outbox: Outbox::new(8192),
            device,
            stats: MotorStats::default(),
            command_arrivals: Vec::with_capacity(MAX_ARRIVALS),
        }
    }

    pub fn device(&self) -> &MotorDevice {
        &self.device
    }

    pub fn device_mut(&mut self) -> &mut MotorDevice {
        &mut self.device
    }

    pub fn stats(&self) -> MotorStats {
        self.stats
    }

    /// Packets received with a bad CRC.
    pub fn crc_errors(&self) -> u64 {
        self.parser.stats().bad_crc
    }

    /// Reads whatever the host sent, answers every instruction, writes the replies; returns
    /// the bytes read.
    pub fn service(&mut self, now_ns: u64, faults: MotorFaults) -> std::io::Result<usize> {
        if self.link.poll_reader() == ReaderChange::Disconnected {
            self.parser.reset();
            self.outbox.clear();
        }
        let Some(pty) = self.link.pty() else { return Ok(0) };
        let mut input = [0u8; READ_CHUNK_LEN];
        let mut reply = [0u8; REPLY_BUF_LEN];
        let mut total = 0;
        for _ in 0..4 {
            let n = pty.read_now(&mut input)?;
            if n == 0 {
                break;
            }
            total += n;
            let rx_ns = monotonic_ns();
            let Self { parser, outbox, device, stats, command_arrivals, .. } = self;
            parser.push_slice(&input[..n], |packet| {
                let Packet::Instruction(packet) = packet else { return };
                stats.packets += 1;
                let Ok(handled) = device.handle(&packet, now_ns, &mut reply) else { return };
                if handled.written.is_some_and(|w| device.is_command(w)) && command_arrivals.len() < MAX_ARRIVALS {
                    command_arrivals.push(rx_ns);
                }
                if handled.reply_len == 0 || faults.silent {
                    return;
                }
                let bytes = &mut reply[..handled.reply_len];
                spoil(bytes, faults);
                if !outbox.push(bytes) {
                    stats.replies_dropped += 1;
                }
            });
        }
        self.outbox.flush(pty)?;
        Ok(total)
    }

    /// Waits until bytes arrive or `deadline_ns` passes; true if there are bytes.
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

/// Applies the CRC and wrong-id faults to each status frame in `bytes`.
fn spoil(bytes: &mut [u8], faults: MotorFaults) {
    if !(faults.bad_crc || faults.wrong_id) {
        return;
    }
    let mut start = 0usize;
    while start + 7 <= bytes.len() {
        let len = usize::from(u16::from_le_bytes([bytes[start + 5], bytes[start + 6]]));
        let end = start + 7 + len;
        let Some(frame) = bytes.get_mut(start..end) else { return };
        if frame.len() < 10 {
            return;
        }
        let crc_at = frame.len() - 2;
        if faults.wrong_id {
            let id = frame[4];
            frame[4] = if id >= MAX_ID { 1 } else { id + 1 };
            let crc = crc16(&frame[..crc_at]).to_le_bytes();
            frame[crc_at..].copy_from_slice(&crc);
        }
        if faults.bad_crc {
            frame[crc_at] ^= 0x5A;
        }
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_dxl::packet::{StatusError, encode_status};

    fn two_statuses() -> Vec<u8> {
        let mut buf = [0u8; 64];
        let mut v = Vec::new();
        let n = encode_status(&mut buf, 1, StatusError::NONE, &[1, 2, 3, 4]).unwrap_or(0);
        v.extend_from_slice(&buf[..n]);
        let n = encode_status(&mut buf, 2, StatusError::NONE, &[5, 6, 7, 8]).unwrap_or(0);
        v.extend_from_slice(&buf[..n]);
        v
    }

    fn decode(bytes: &[u8]) -> (Vec<(u8, Vec<u8>)>, u64) {
        let mut parser: Parser<256> = Parser::new();
        let mut out = Vec::new();
        parser.push_slice(bytes, |p| {
            if let Packet::Status(s) = p {
                out.push((s.id, s.params.to_vec()));
            }
        });
        (out, parser.stats().bad_crc)
    }

    #[test]
    fn wrong_id_keeps_a_valid_crc_and_bad_crc_breaks_every_frame() {
        let mut bytes = two_statuses();
        spoil(&mut bytes, MotorFaults { wrong_id: true, ..MotorFaults::default() });
        assert_eq!(decode(&bytes), (vec![(2, vec![1, 2, 3, 4]), (3, vec![5, 6, 7, 8])], 0));
        let mut bytes = two_statuses();
        spoil(&mut bytes, MotorFaults { bad_crc: true, ..MotorFaults::default() });
        assert_eq!(decode(&bytes), (vec![], 2));
    }
}
