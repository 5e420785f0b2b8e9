//! Dynamixel Protocol 2.0 as a sans-IO codec.
//!
//! The motor-bridge talks to the OpenCR (or to XL430 wheels) and the test emulators play those
//! devices; both sides share this crate so that framing, CRC, byte stuffing and the control-table
//! layout are written once. Nothing here touches a port, a clock or the heap: encoders write into
//! caller buffers, the [`Parser`] owns a fixed-size buffer, and decoded packets borrow from it.
//!
//! - [`crc`]: the protocol's CRC-16.
//! - [`command`]: the host's wheel-command encoders (rounding and clamping to the limits).
//! - [`error`]: why a packet could not be encoded or decoded.
//! - [`stuffing`]: the `FF FF FD` -> `FF FF FD FD` byte stuffing.
//! - [`packet`]: frame layout, packet encoding and one-shot frame decoding.
//! - [`instruction`]: typed encoders and parameter decoders per instruction.
//! - [`parser`]: the incremental, resynchronising stream parser.
//! - [`table`]: OpenCR and XL430 control-table layouts.
//! - [`units`]: raw values <-> SI units, with saturation.
//! - [`device`]: the device side (control table with access rights and a generic responder).
//!
//! ```
//! use lightseek_dxl::{Packet, Parser, instruction};
//!
//! // Host: Read 4 bytes of present position from wheel 1.
//! let mut frame = [0u8; 16];
//! let n = instruction::read(&mut frame, 1, 132, 4)?;
//! assert_eq!(frame[..n], [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02, 0x84, 0x00, 0x04, 0x00, 0x1D, 0x15]);
//!
//! // Device (or host, for replies): feed whatever the port delivered.
//! let mut parser: Parser<256> = Parser::new();
//! let mut reads = 0;
//! parser.push_slice(&frame[..n], |packet| {
//!     if let Packet::Instruction(p) = packet {
//!         assert_eq!((p.id, p.params), (1, &[0x84, 0x00, 0x04, 0x00][..]));
//!         reads += 1;
//!     }
//! });
//! assert_eq!(reads, 1);
//! # Ok::<(), lightseek_dxl::EncodeError>(())
//! ```
#![no_std]

pub mod command;
pub mod crc;
pub mod device;
pub mod error;
pub mod instruction;
pub mod packet;
pub mod parser;
pub mod stuffing;
pub mod table;
pub mod units;

pub use device::{ControlTable, Device, Handled, handle};
pub use packet::{
    BROADCAST_ID, DecodeError, DeviceError, EncodeError, Instruction, InstructionPacket, MAX_ID, Packet, StatusError,
    StatusPacket,
};
pub use parser::{Parser, ParserStats};
