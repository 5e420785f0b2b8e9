//! The codec's error types, in their own module so that `packet` and `stuffing` can both use
//! them without depending on each other.

/// Why a packet could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The output buffer cannot hold the frame.
    #[error("output buffer of {capacity} bytes is too small for the packet")]
    BufferTooSmall {
        /// Size of the buffer that was given.
        capacity: usize,
    },
    /// The stuffed body would not fit the 16-bit length field.
    #[error("too many parameters for the 16-bit length field")]
    TooManyParams,
    /// The id is reserved (253, 255), or broadcast where a device id is needed.
    #[error("invalid id {0}")]
    InvalidId(u8),
    /// A Sync Write entry's data does not have the announced length.
    #[error("sync write data of {actual} bytes where {expected} were announced")]
    DataLengthMismatch {
        /// The length every entry must have.
        expected: usize,
        /// The offending entry's length.
        actual: usize,
    },
}

/// Why a complete frame was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// The frame does not start with `FF FF FD 00`.
    #[error("missing FF FF FD 00 header")]
    BadHeader,
    /// Shorter than the smallest frame, or the length field disagrees with the frame size.
    #[error("frame of {frame_len} bytes does not match its length field")]
    BadLength {
        /// Bytes given.
        frame_len: usize,
    },
    /// The id is reserved (253, 255) or broadcast on a status packet.
    #[error("invalid id {0}")]
    InvalidId(u8),
    /// The CRC does not match the frame.
    #[error("CRC mismatch: received 0x{received:04X}, computed 0x{computed:04X}")]
    BadCrc {
        /// CRC carried by the frame.
        received: u16,
        /// CRC of the bytes before it.
        computed: u16,
    },
    /// A status frame without its error byte.
    #[error("status packet without error byte")]
    MissingErrorByte,
}
