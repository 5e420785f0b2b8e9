//! Frame layout, packet encoding and one-shot frame decoding.
//!
//! A frame is `FF FF FD 00 ID LEN_L LEN_H INST [ERR] P1..Pn CRC_L CRC_H`. `LEN` counts every
//! byte after itself (instruction, error byte for status packets, stuffed parameters, CRC).
//! Status packets are frames whose instruction is `0x55`.

use core::fmt;

use crate::crc::crc16;
pub use crate::error::{DecodeError, EncodeError};
use crate::stuffing::{Stuffer, unstuff_in_place};

/// The four bytes every frame starts with.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// Bytes before the instruction: header, id and the two length bytes.
pub const PREFIX_LEN: usize = 7;
/// Smallest frame: an instruction without parameters (prefix, instruction, CRC).
pub const MIN_FRAME_LEN: usize = PREFIX_LEN + 1 + 2;
/// Largest id a single device can have.
pub const MAX_ID: u8 = 252;
/// Id that addresses every device at once.
pub const BROADCAST_ID: u8 = 0xFE;

/// Whether an instruction packet may carry this id (a device id or broadcast).
#[must_use]
pub const fn is_valid_instruction_id(id: u8) -> bool {
    id <= MAX_ID || id == BROADCAST_ID
}

/// Whether a status packet may carry this id (status always comes from one device).
#[must_use]
pub const fn is_valid_status_id(id: u8) -> bool {
    id <= MAX_ID
}

/// Instruction byte. A newtype rather than an enum so that codes this crate does not know
/// still parse (a device must answer them with an instruction error, not lose them).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Instruction(pub u8);

impl Instruction {
    /// Is a device there; answered with model number and firmware version.
    pub const PING: Self = Self(0x01);
    /// Read `len` bytes from `addr`.
    pub const READ: Self = Self(0x02);
    /// Write bytes at `addr`.
    pub const WRITE: Self = Self(0x03);
    /// Stage a write until `ACTION`.
    pub const REG_WRITE: Self = Self(0x04);
    /// Apply staged writes.
    pub const ACTION: Self = Self(0x05);
    /// Restore factory settings.
    pub const FACTORY_RESET: Self = Self(0x06);
    /// Restart the device.
    pub const REBOOT: Self = Self(0x08);
    /// Clear the multi-turn counter or errors.
    pub const CLEAR: Self = Self(0x10);
    /// A status (reply) packet.
    pub const STATUS: Self = Self(0x55);
    /// Read the same range from several devices.
    pub const SYNC_READ: Self = Self(0x82);
    /// Write the same range on several devices.
    pub const SYNC_WRITE: Self = Self(0x83);
    /// Read different ranges from several devices.
    pub const BULK_READ: Self = Self(0x92);
    /// Write different ranges on several devices.
    pub const BULK_WRITE: Self = Self(0x93);

    /// Protocol name of a known code.
    #[must_use]
    pub const fn name(self) -> Option<&'static str> {
        Some(match self {
            Self::PING => "Ping",
            Self::READ => "Read",
            Self::WRITE => "Write",
            Self::REG_WRITE => "RegWrite",
            Self::ACTION => "Action",
            Self::FACTORY_RESET => "FactoryReset",
            Self::REBOOT => "Reboot",
            Self::CLEAR => "Clear",
            Self::STATUS => "Status",
            Self::SYNC_READ => "SyncRead",
            Self::SYNC_WRITE => "SyncWrite",
            Self::BULK_READ => "BulkRead",
            Self::BULK_WRITE => "BulkWrite",
            _ => return None,
        })
    }
}

impl fmt::Debug for Instruction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.name() {
            Some(name) => f.write_str(name),
            None => write!(f, "Instruction(0x{:02X})", self.0),
        }
    }
}

/// Error number a device puts in the low 7 bits of a status packet's error byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, thiserror::Error)]
pub enum DeviceError {
    /// The device failed to process the instruction.
    #[error("result fail")]
    ResultFail,
    /// Undefined instruction, or Action without a staged RegWrite.
    #[error("instruction error")]
    Instruction,
    /// The instruction packet's CRC did not match.
    #[error("CRC error")]
    Crc,
    /// Data to write is outside the item's range (also: address outside the table).
    #[error("data range error")]
    DataRange,
    /// Data shorter or longer than the item it targets.
    #[error("data length error")]
    DataLength,
    /// Data exceeds a configured limit.
    #[error("data limit error")]
    DataLimit,
    /// Write to a read-only item, or an EEPROM item while torque is on.
    #[error("access error")]
    Access,
    /// A number the protocol does not define (8..=127).
    #[error("undefined device error {0}")]
    Other(u8),
}

impl DeviceError {
    /// The 7-bit error number.
    #[must_use]
    pub const fn number(self) -> u8 {
        match self {
            Self::ResultFail => 1,
            Self::Instruction => 2,
            Self::Crc => 3,
            Self::DataRange => 4,
            Self::DataLength => 5,
            Self::DataLimit => 6,
            Self::Access => 7,
            Self::Other(n) => n & 0x7F,
        }
    }

    /// The error for a 7-bit number; `None` for 0 (no error).
    #[must_use]
    pub const fn from_number(number: u8) -> Option<Self> {
        Some(match number & 0x7F {
            0 => return None,
            1 => Self::ResultFail,
            2 => Self::Instruction,
            3 => Self::Crc,
            4 => Self::DataRange,
            5 => Self::DataLength,
            6 => Self::DataLimit,
            7 => Self::Access,
            n => Self::Other(n),
        })
    }
}

/// The error byte of a status packet: bit 7 is the hardware alert flag (see the device's
/// hardware error item), bits 0..=6 an error number about this instruction.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StatusError(u8);

impl StatusError {
    /// No alert, no error.
    pub const NONE: Self = Self(0);
    const ALERT_BIT: u8 = 0x80;

    /// From the raw byte on the wire.
    #[must_use]
    pub const fn from_byte(byte: u8) -> Self {
        Self(byte)
    }

    /// From an alert flag and an optional error.
    #[must_use]
    pub const fn new(alert: bool, error: Option<DeviceError>) -> Self {
        let number = match error {
            Some(e) => e.number(),
            None => 0,
        };
        Self(if alert { Self::ALERT_BIT | number } else { number })
    }

    /// The raw byte on the wire.
    #[must_use]
    pub const fn byte(self) -> u8 {
        self.0
    }

    /// The device reports a hardware error (overheat, overload, ...).
    #[must_use]
    pub const fn alert(self) -> bool {
        self.0 & Self::ALERT_BIT != 0
    }

    /// The error about the instruction, `None` when it succeeded.
    #[must_use]
    pub const fn error(self) -> Option<DeviceError> {
        DeviceError::from_number(self.0)
    }
}

impl From<DeviceError> for StatusError {
    fn from(error: DeviceError) -> Self {
        Self::new(false, Some(error))
    }
}

impl fmt::Debug for StatusError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("StatusError").field("alert", &self.alert()).field("error", &self.error()).finish()
    }
}

/// An instruction packet whose parameters borrow from the frame buffer (unstuffed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InstructionPacket<'a> {
    /// Target device, or [`BROADCAST_ID`].
    pub id: u8,
    /// What to do.
    pub instruction: Instruction,
    /// Raw (unstuffed) parameters.
    pub params: &'a [u8],
}

impl InstructionPacket<'_> {
    /// Encodes this packet into `buf`; see [`encode_instruction`].
    ///
    /// # Errors
    /// As [`encode_instruction`].
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        encode_instruction(buf, self.id, self.instruction, self.params)
    }
}

/// A status packet whose parameters borrow from the frame buffer (unstuffed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusPacket<'a> {
    /// Device that answered.
    pub id: u8,
    /// Alert flag and error number.
    pub error: StatusError,
    /// Raw (unstuffed) parameters.
    pub params: &'a [u8],
}

impl StatusPacket<'_> {
    /// Encodes this packet into `buf`; see [`encode_status`].
    ///
    /// # Errors
    /// As [`encode_status`].
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        encode_status(buf, self.id, self.error, self.params)
    }
}

/// A decoded frame: an instruction (host to device) or a status (device to host).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Packet<'a> {
    /// Host to device.
    Instruction(InstructionPacket<'a>),
    /// Device to host.
    Status(StatusPacket<'a>),
}

/// Builds one frame in a caller buffer, stuffing parameters as they are pushed, so that
/// multi-part parameter lists (Sync Write) need no scratch copy.
#[derive(Debug)]
pub struct PacketWriter<'b> {
    buf: &'b mut [u8],
    len: usize,
    stuffer: Stuffer,
}

impl<'b> PacketWriter<'b> {
    /// Starts an instruction packet.
    ///
    /// # Errors
    /// [`EncodeError::InvalidId`] for ids 253 and 255, [`EncodeError::BufferTooSmall`] if
    /// `buf` cannot hold even an empty packet.
    pub fn instruction(buf: &'b mut [u8], id: u8, instruction: Instruction) -> Result<Self, EncodeError> {
        if !is_valid_instruction_id(id) {
            return Err(EncodeError::InvalidId(id));
        }
        Self::start(buf, id, instruction)
    }

    /// Starts a status packet (instruction 0x55 and the error byte).
    ///
    /// # Errors
    /// [`EncodeError::InvalidId`] for broadcast and reserved ids, [`EncodeError::BufferTooSmall`]
    /// if `buf` cannot hold even an empty packet.
    pub fn status(buf: &'b mut [u8], id: u8, error: StatusError) -> Result<Self, EncodeError> {
        if !is_valid_status_id(id) {
            return Err(EncodeError::InvalidId(id));
        }
        let mut writer = Self::start(buf, id, Instruction::STATUS)?;
        writer.push(&[error.byte()])?;
        Ok(writer)
    }

    fn start(buf: &'b mut [u8], id: u8, instruction: Instruction) -> Result<Self, EncodeError> {
        if buf.len() < MIN_FRAME_LEN {
            return Err(EncodeError::BufferTooSmall { capacity: buf.len() });
        }
        buf[..4].copy_from_slice(&HEADER);
        buf[4] = id;
        // Length is patched in by `finish`.
        buf[5] = 0;
        buf[6] = 0;
        let mut writer = Self { buf, len: PREFIX_LEN, stuffer: Stuffer::default() };
        writer.push(&[instruction.0])?;
        Ok(writer)
    }

    /// Appends raw parameter bytes (stuffing is applied here).
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] when the bytes and the CRC no longer fit.
    pub fn push(&mut self, bytes: &[u8]) -> Result<(), EncodeError> {
        for &byte in bytes {
            let extra = self.stuffer.needs_stuffing_after(byte);
            let end = self.len + 1 + usize::from(extra);
            // Always keep room for the CRC.
            if end + 2 > self.buf.len() {
                return Err(EncodeError::BufferTooSmall { capacity: self.buf.len() });
            }
            self.buf[self.len] = byte;
            if extra {
                self.buf[self.len + 1] = 0xFD;
            }
            self.len = end;
        }
        Ok(())
    }

    /// Writes length and CRC and returns the frame length (`buf[..len]` is the frame).
    ///
    /// # Errors
    /// [`EncodeError::TooManyParams`] when the body does not fit the length field.
    pub fn finish(self) -> Result<usize, EncodeError> {
        let length_field = self.len - PREFIX_LEN + 2;
        let length_field = u16::try_from(length_field).map_err(|_| EncodeError::TooManyParams)?;
        self.buf[5..7].copy_from_slice(&length_field.to_le_bytes());
        let crc = crc16(&self.buf[..self.len]);
        self.buf[self.len..self.len + 2].copy_from_slice(&crc.to_le_bytes());
        Ok(self.len + 2)
    }
}

/// Encodes an instruction packet into `buf` and returns the frame length.
///
/// # Errors
/// [`EncodeError::InvalidId`], [`EncodeError::BufferTooSmall`], [`EncodeError::TooManyParams`].
pub fn encode_instruction(
    buf: &mut [u8],
    id: u8,
    instruction: Instruction,
    params: &[u8],
) -> Result<usize, EncodeError> {
    let mut writer = PacketWriter::instruction(buf, id, instruction)?;
    writer.push(params)?;
    writer.finish()
}

/// Encodes a status packet into `buf` and returns the frame length.
///
/// # Errors
/// [`EncodeError::InvalidId`], [`EncodeError::BufferTooSmall`], [`EncodeError::TooManyParams`].
pub fn encode_status(buf: &mut [u8], id: u8, error: StatusError, params: &[u8]) -> Result<usize, EncodeError> {
    let mut writer = PacketWriter::status(buf, id, error)?;
    writer.push(params)?;
    writer.finish()
}

/// Total frame length announced by a frame prefix (`None` until the 7 prefix bytes are there).
pub(crate) fn announced_frame_len(prefix: &[u8]) -> Option<usize> {
    let length = u16::from_le_bytes([*prefix.get(5)?, *prefix.get(6)?]);
    Some(PREFIX_LEN + usize::from(length))
}

/// Checks and decodes exactly one complete frame, unstuffing its body in place; the returned
/// packet borrows `frame`.
///
/// # Errors
/// Any [`DecodeError`]; `frame` is left untouched then.
pub fn decode_frame(frame: &mut [u8]) -> Result<Packet<'_>, DecodeError> {
    check_frame(frame)?;
    Ok(build_packet(frame))
}

/// Every check [`decode_frame`] makes, without touching the bytes (so the parser can reject a
/// candidate and rescan it).
pub(crate) fn check_frame(frame: &[u8]) -> Result<(), DecodeError> {
    if frame.len() < MIN_FRAME_LEN {
        return Err(DecodeError::BadLength { frame_len: frame.len() });
    }
    if frame[..4] != HEADER {
        return Err(DecodeError::BadHeader);
    }
    if announced_frame_len(frame) != Some(frame.len()) {
        return Err(DecodeError::BadLength { frame_len: frame.len() });
    }
    let crc_at = frame.len() - 2;
    let received = u16::from_le_bytes([frame[crc_at], frame[crc_at + 1]]);
    let computed = crc16(&frame[..crc_at]);
    if received != computed {
        return Err(DecodeError::BadCrc { received, computed });
    }
    let id = frame[4];
    let is_status = Instruction(frame[PREFIX_LEN]) == Instruction::STATUS;
    let id_ok = if is_status { is_valid_status_id(id) } else { is_valid_instruction_id(id) };
    if !id_ok {
        return Err(DecodeError::InvalidId(id));
    }
    if is_status && crc_at < PREFIX_LEN + 2 {
        return Err(DecodeError::MissingErrorByte);
    }
    Ok(())
}

/// Unstuffs a frame that passed [`check_frame`] and views it as a packet.
pub(crate) fn build_packet(frame: &mut [u8]) -> Packet<'_> {
    let id = frame.get(4).copied().unwrap_or_default();
    let body_end = frame.len().saturating_sub(2).max(PREFIX_LEN);
    let body = frame.get_mut(PREFIX_LEN..body_end).unwrap_or_default();
    // Stuffing spans instruction..last parameter. The first two bytes of that span can never be
    // a removed FD, so instruction and error byte keep their offsets.
    let body_len = unstuff_in_place(body);
    let body = &body[..body_len];
    let instruction = Instruction(body.first().copied().unwrap_or_default());
    if instruction == Instruction::STATUS {
        let error = StatusError::from_byte(body.get(1).copied().unwrap_or_default());
        Packet::Status(StatusPacket { id, error, params: body.get(2..).unwrap_or_default() })
    } else {
        Packet::Instruction(InstructionPacket { id, instruction, params: body.get(1..).unwrap_or_default() })
    }
}
