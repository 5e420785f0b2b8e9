//! Byte stuffing keeps the header pattern `FF FF FD 00` out of packet bodies: from the
//! instruction byte to the last parameter, every `FF FF FD` is followed by an extra `FD`.
//! A receiver therefore never mistakes `FF FF FD FD` for a header, and drops that extra `FD`
//! after the CRC (which covers the stuffed bytes) has been checked.

use crate::error::EncodeError;

/// Streaming matcher for the `FF FF FD` pattern on the raw (unstuffed) side.
///
/// It counts how many trailing bytes match a prefix of the pattern; `FF FF FF` keeps the last
/// two, so overlapping runs of `FF` are handled.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Stuffer {
    matched: u8,
}

impl Stuffer {
    /// Feeds one raw byte; true means an `FD` must be emitted right after it.
    pub(crate) fn needs_stuffing_after(&mut self, byte: u8) -> bool {
        match (byte, self.matched) {
            (0xFF, m) => {
                self.matched = if m >= 2 { 2 } else { m + 1 };
                false
            }
            (0xFD, 2) => {
                // The inserted FD ends the pattern; the window restarts empty.
                self.matched = 0;
                true
            }
            _ => {
                self.matched = 0;
                false
            }
        }
    }
}

/// Length of `raw` after stuffing.
#[must_use]
pub fn stuffed_len(raw: &[u8]) -> usize {
    let mut stuffer = Stuffer::default();
    raw.iter().filter(|&&b| stuffer.needs_stuffing_after(b)).count() + raw.len()
}

/// Writes the stuffed form of `raw` into `out` and returns its length.
///
/// # Errors
/// [`EncodeError::BufferTooSmall`] when `out` cannot hold the stuffed bytes.
pub fn stuff(raw: &[u8], out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut stuffer = Stuffer::default();
    let mut len = 0;
    for &byte in raw {
        let extra = stuffer.needs_stuffing_after(byte);
        let needed = len + 1 + usize::from(extra);
        if needed > out.len() {
            return Err(EncodeError::BufferTooSmall { capacity: out.len() });
        }
        out[len] = byte;
        if extra {
            out[len + 1] = 0xFD;
        }
        len = needed;
    }
    Ok(len)
}

/// Removes stuffing in place and returns the unstuffed length (the prefix of `data` that
/// now holds the raw bytes).
///
/// An `FF FF FD` followed by something other than `FD` cannot come from a correct sender;
/// it is kept as is rather than rejected, since the CRC already vouched for the bytes.
#[must_use]
pub fn unstuff_in_place(data: &mut [u8]) -> usize {
    // Number of trailing kept bytes matching a prefix of FF FF FD (3 = whole pattern seen).
    let mut matched = 0u8;
    let mut write = 0;
    for read in 0..data.len() {
        let byte = data[read];
        if matched == 3 && byte == 0xFD {
            matched = 0;
            continue;
        }
        matched = match (byte, matched) {
            (0xFF, 3) => 1,
            (0xFF, m) => {
                if m >= 2 {
                    2
                } else {
                    m + 1
                }
            }
            (0xFD, 2) => 3,
            _ => 0,
        };
        data[write] = byte;
        write += 1;
    }
    write
}
