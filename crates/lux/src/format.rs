//! Writes lines in exactly the wire format, checksum and `\r\n` included: for the fake
//! sensor, for tests, and as the reference the firmware follows.

use core::fmt::Write;

use crate::checksum::{checksum, checksum_hex};
use crate::record::SensorKind;
use crate::wire::{
    CHECKSUM_MARK, DECIMALS, FIELD_SEPARATOR, MAX_FRAME_LEN, MAX_LINE_LEN, START, TAG_BOOT, TAG_ERROR, TAG_SAMPLE,
};

/// Longest line any formatter writes; an output buffer of this size always suffices.
pub const MAX_FORMATTED_LEN: usize = MAX_LINE_LEN;

/// Why nothing was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FormatError {
    /// A number to write is NaN or infinite; the wire cannot carry it.
    #[error("number is not finite")]
    NonFinite,
    /// A text field is empty or holds a byte the wire reserves (`$`, `*`, `,`) or a
    /// non-printable byte.
    #[error("field is empty or holds a reserved or non-printable byte")]
    InvalidField,
    /// The line would exceed the 82-byte limit.
    #[error("line would be {len} bytes, more than 82")]
    TooLong {
        /// Length it would have had, `\r\n` included.
        len: usize,
    },
    /// `out` is shorter than the line.
    #[error("output buffer holds {available} bytes, line needs {needed}")]
    BufferTooSmall {
        /// Bytes the line needs.
        needed: usize,
        /// Bytes `out` has.
        available: usize,
    },
}

/// Writes `$LUX,<seq>,<ms>,<value>*XX\r\n` with the value at two decimals; returns its
/// length. Negative values are written as given (the parser rejects them), so fault
/// injection can use this too.
pub fn format_sample(seq: u32, device_ms: u32, value: f64, out: &mut [u8]) -> Result<usize, FormatError> {
    if !value.is_finite() {
        return Err(FormatError::NonFinite);
    }
    let mut body = BodyBuf::new();
    body.write_args(format_args!("{TAG_SAMPLE},{seq},{device_ms},{value:.DECIMALS$}"))?;
    format_frame(body.finish()?, out)
}

/// Writes `$LUXBOOT,<version>,<kind>,<rate_hz>*XX\r\n` with the rate at two decimals.
pub fn format_boot(version: &str, kind: SensorKind<'_>, rate_hz: f64, out: &mut [u8]) -> Result<usize, FormatError> {
    if !rate_hz.is_finite() {
        return Err(FormatError::NonFinite);
    }
    let kind = kind.as_wire();
    if !is_text_field(version) || !is_text_field(kind) {
        return Err(FormatError::InvalidField);
    }
    let mut body = BodyBuf::new();
    body.write_args(format_args!("{TAG_BOOT},{version},{kind},{rate_hz:.DECIMALS$}"))?;
    format_frame(body.finish()?, out)
}

/// Writes `$LUXERR,<seq>,<ms>,<code>*XX\r\n`.
pub fn format_error(seq: u32, device_ms: u32, code: u32, out: &mut [u8]) -> Result<usize, FormatError> {
    let mut body = BodyBuf::new();
    body.write_args(format_args!("{TAG_ERROR},{seq},{device_ms},{code}"))?;
    format_frame(body.finish()?, out)
}

/// Wraps any printable `body` (no `$`, `*`) as `$<body>*XX\r\n`: the building block of
/// the other formatters, and a way for fault injection to send well-checksummed lines
/// with bad content (`LUX,1,2,nan`).
pub fn format_frame(body: &[u8], out: &mut [u8]) -> Result<usize, FormatError> {
    let printable = |b: &u8| (0x20..=0x7E).contains(b) && *b != START && *b != CHECKSUM_MARK;
    if !body.iter().all(printable) {
        return Err(FormatError::InvalidField);
    }
    let needed = body.len() + 6;
    if needed > MAX_LINE_LEN {
        return Err(FormatError::TooLong { len: needed });
    }
    let available = out.len();
    let Some(out) = out.get_mut(..needed) else {
        return Err(FormatError::BufferTooSmall { needed, available });
    };
    let (start, rest) = out.split_at_mut(1);
    let (body_out, tail) = rest.split_at_mut(body.len());
    start.copy_from_slice(&[START]);
    body_out.copy_from_slice(body);
    let [hi, lo] = checksum_hex(checksum(body));
    tail.copy_from_slice(&[CHECKSUM_MARK, hi, lo, b'\r', b'\n']);
    Ok(needed)
}

fn is_text_field(text: &str) -> bool {
    !text.is_empty()
        && text.bytes().all(|b| (0x20..=0x7E).contains(&b) && ![START, CHECKSUM_MARK, FIELD_SEPARATOR].contains(&b))
}

/// Room for the longest body that still fits a line (`$`, `*XX` and `\r\n` excluded).
const MAX_BODY_LEN: usize = MAX_FRAME_LEN - 4;

/// Fixed buffer that `write!` formats into. It never reports an error mid-way, so the
/// full length of an oversized body is known and returned in [`FormatError::TooLong`].
struct BodyBuf {
    bytes: [u8; MAX_BODY_LEN],
    len: usize,
    attempted: usize,
}

impl BodyBuf {
    fn new() -> Self {
        Self { bytes: [0; MAX_BODY_LEN], len: 0, attempted: 0 }
    }

    /// The body, or the line length it would have needed.
    /// Formats into the buffer. Overflow is only counted here and reported by `finish`; an
    /// error from a `Display` impl (none of ours fails) is reported as too long.
    fn write_args(&mut self, args: core::fmt::Arguments<'_>) -> Result<(), FormatError> {
        core::fmt::write(self, args).map_err(|_| FormatError::TooLong { len: self.attempted.saturating_add(6) })
    }

    fn finish(&self) -> Result<&[u8], FormatError> {
        match self.bytes.get(..self.len) {
            Some(body) if self.attempted == self.len => Ok(body),
            _ => Err(FormatError::TooLong { len: self.attempted.saturating_add(6) }),
        }
    }
}

impl Write for BodyBuf {
    fn write_str(&mut self, text: &str) -> core::fmt::Result {
        let fits = self.attempted == self.len;
        self.attempted = self.attempted.saturating_add(text.len());
        if fits && let Some(slot) = self.bytes.get_mut(self.len..self.attempted) {
            slot.copy_from_slice(text.as_bytes());
            self.len = self.attempted;
        }
        Ok(())
    }
}
