//! One frame to one typed record: structure, checksum, fields, ranges. Stateless; the
//! sequence logic lives in [`sequence`](crate::sequence).

use crate::checksum::{checksum, parse_checksum_hex};
use crate::config::ParserConfig;
use crate::number::{DecimalError, parse_decimal, parse_u32};
use crate::reject::RejectKind;
use crate::wire::{
    CHECKSUM_MARK, FIELD_SEPARATOR, KIND_BH1750, KIND_PHOTODIODE, MAX_FRAME_LEN, START, TAG_BOOT, TAG_ERROR, TAG_SAMPLE,
};

/// Sensor named in the boot banner; decides whether values are lux or ADC counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SensorKind<'a> {
    /// BH1750 over I2C; values are lux.
    Bh1750,
    /// Analog photodiode or LDR; values are (oversampled) ADC counts.
    Photodiode,
    /// A kind this library does not know; kept verbatim.
    Other(&'a str),
}

impl<'a> SensorKind<'a> {
    /// Maps the banner's kind field to a kind.
    pub fn from_wire(name: &'a str) -> Self {
        match name {
            KIND_BH1750 => Self::Bh1750,
            KIND_PHOTODIODE => Self::Photodiode,
            other => Self::Other(other),
        }
    }

    /// The name as written on the wire.
    pub fn as_wire(&self) -> &'a str {
        match self {
            Self::Bh1750 => KIND_BH1750,
            Self::Photodiode => KIND_PHOTODIODE,
            Self::Other(name) => name,
        }
    }
}

/// A frame that passed every check of [`parse_line`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record<'a> {
    /// `$LUX,<seq>,<ms>,<value>*XX`.
    Sample {
        /// Sample-slot counter, 0 after boot, wraps at `u32::MAX`.
        seq: u32,
        /// Device milliseconds since boot, wraps at `u32::MAX`.
        device_ms: u32,
        /// Lux (BH1750) or ADC count (photodiode), `0..=max_value`.
        value: f64,
    },
    /// `$LUXBOOT,<version>,<kind>,<rate_hz>*XX`.
    Boot {
        /// Firmware version text, non-empty.
        version: &'a str,
        /// Sensor kind.
        kind: SensorKind<'a>,
        /// Nominal sample rate, > 0.
        rate_hz: f64,
    },
    /// `$LUXERR,<seq>,<ms>,<code>*XX`: the slot `seq` produced no value.
    DeviceError {
        /// Sample-slot counter (shared with samples).
        seq: u32,
        /// Device milliseconds since boot.
        device_ms: u32,
        /// See [`error_code`](crate::error_code).
        code: u32,
    },
}

/// Parses one frame, `$` through the checksum digits, with an optional `\r\n`, `\n` or
/// `\r` after them.
pub fn parse_line<'a>(line: &'a [u8], config: &ParserConfig) -> Result<Record<'a>, RejectKind> {
    let frame = strip_terminator(line);
    if frame.len() > MAX_FRAME_LEN {
        return Err(RejectKind::Overlong);
    }
    if frame.first() != Some(&START) {
        return Err(RejectKind::Garbage);
    }
    let body = checked_body(frame)?;
    let text = core::str::from_utf8(body).map_err(|_| RejectKind::Malformed)?;
    let mut fields = [""; 4];
    let mut count = 0usize;
    for field in text.split(char::from(FIELD_SEPARATOR)) {
        let slot = fields.get_mut(count).ok_or(RejectKind::Malformed)?;
        *slot = field;
        count += 1;
    }
    if count != fields.len() {
        return Err(RejectKind::Malformed);
    }
    let [tag, a, b, c] = fields;
    match tag {
        TAG_SAMPLE => Ok(Record::Sample {
            seq: parse_u32(a.as_bytes()).ok_or(RejectKind::Malformed)?,
            device_ms: parse_u32(b.as_bytes()).ok_or(RejectKind::Malformed)?,
            value: sample_value(c, config)?,
        }),
        TAG_BOOT => {
            if a.is_empty() || b.is_empty() {
                return Err(RejectKind::Malformed);
            }
            Ok(Record::Boot { version: a, kind: SensorKind::from_wire(b), rate_hz: rate_value(c)? })
        }
        TAG_ERROR => Ok(Record::DeviceError {
            seq: parse_u32(a.as_bytes()).ok_or(RejectKind::Malformed)?,
            device_ms: parse_u32(b.as_bytes()).ok_or(RejectKind::Malformed)?,
            code: parse_u32(c.as_bytes()).ok_or(RejectKind::Malformed)?,
        }),
        _ => Err(RejectKind::Malformed),
    }
}

fn strip_terminator(line: &[u8]) -> &[u8] {
    let line = line.strip_suffix(b"\n").unwrap_or(line);
    line.strip_suffix(b"\r").unwrap_or(line)
}

/// Returns the bytes between `$` and `*` once the checksum matches and they are printable.
fn checked_body(frame: &[u8]) -> Result<&[u8], RejectKind> {
    let [.., mark, hi, lo] = frame else {
        return Err(RejectKind::Malformed);
    };
    if *mark != CHECKSUM_MARK || frame.len() < 4 {
        return Err(RejectKind::Malformed);
    }
    let sent = parse_checksum_hex([*hi, *lo]).ok_or(RejectKind::Malformed)?;
    let body = frame.get(1..frame.len() - 3).ok_or(RejectKind::Malformed)?;
    if checksum(body) != sent {
        return Err(RejectKind::BadChecksum);
    }
    let printable = |b: &u8| (0x20..=0x7E).contains(b) && *b != START && *b != CHECKSUM_MARK;
    if !body.iter().all(printable) {
        return Err(RejectKind::Malformed);
    }
    Ok(body)
}

fn sample_value(field: &str, config: &ParserConfig) -> Result<f64, RejectKind> {
    let value = parse_decimal(field.as_bytes()).map_err(decimal_reject)?;
    if (0.0..=config.max_value()).contains(&value) { Ok(value) } else { Err(RejectKind::OutOfRange) }
}

fn rate_value(field: &str) -> Result<f64, RejectKind> {
    let rate_hz = parse_decimal(field.as_bytes()).map_err(decimal_reject)?;
    if rate_hz > 0.0 { Ok(rate_hz) } else { Err(RejectKind::OutOfRange) }
}

fn decimal_reject(error: DecimalError) -> RejectKind {
    match error {
        DecimalError::Malformed => RejectKind::Malformed,
        DecimalError::NonFinite => RejectKind::NonFinite,
        DecimalError::Overflow => RejectKind::OutOfRange,
    }
}
