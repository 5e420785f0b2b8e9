//! The fake light-sensor microcontroller: turns the world's sensor readings into `$LUX`
//! lines (boot banner first), with the light-stream faults applied.

use core::fmt::Write;

use lightseek_lux::{FormatError, MAX_FORMATTED_LEN, SensorKind, format_boot, format_frame, format_sample};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Firmware version the banner announces.
pub const FIRMWARE_VERSION: &str = concat!("lightseek-emu-", env!("CARGO_PKG_VERSION"));

/// Bytes of garbage sent in place of one line during a `garbage` fault.
pub const GARBAGE_LEN: usize = 24;

/// Longest output for one reading.
pub const MAX_OUTPUT_LEN: usize = if MAX_FORMATTED_LEN > GARBAGE_LEN { MAX_FORMATTED_LEN } else { GARBAGE_LEN };

/// Which light faults are in force for one reading.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LightFaults {
    /// Random bytes instead of the line.
    pub garbage: bool,
    /// No line (the sequence number still advances, so the reader sees a gap).
    pub drop: bool,
    /// The value of the first frozen reading, repeated.
    pub freeze: bool,
    /// The value `nan`, with a correct checksum.
    pub nan: bool,
}

/// What one reading turned into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Emitted {
    /// Nothing (a `drop` fault).
    Nothing,
    /// A line (or garbage) of this many bytes at the start of the output buffer.
    Bytes(usize),
}

/// The microcontroller's state: sequence counter, its clock's zero, the frozen value.
#[derive(Debug, Clone)]
pub struct FakeSensor {
    rate_hz: f64,
    seq: u32,
    /// World time of the last boot; device ms count from here.
    boot_s: f64,
    frozen: Option<f64>,
    rng: StdRng,
}

impl FakeSensor {
    /// A freshly booted device at world time `t_s`; `seed` drives the garbage bytes.
    pub fn new(rate_hz: f64, t_s: f64, seed: u64) -> Self {
        Self { rate_hz, seq: 0, boot_s: t_s, frozen: None, rng: StdRng::seed_from_u64(seed) }
    }

    /// Reboots: seq and device clock restart at 0 from `t_s`.
    pub fn reboot(&mut self, t_s: f64) {
        self.seq = 0;
        self.boot_s = t_s;
        self.frozen = None;
    }

    /// The boot banner; returns its length.
    ///
    /// # Errors
    /// [`FormatError`] if the rate is not finite.
    pub fn banner(&self, out: &mut [u8; MAX_OUTPUT_LEN]) -> Result<usize, FormatError> {
        format_boot(FIRMWARE_VERSION, SensorKind::Bh1750, self.rate_hz, out)
    }

    /// Device milliseconds at world time `t_s` (wrapping like the firmware's u32).
    pub fn device_ms(&self, t_s: f64) -> u32 {
        let ms = ((t_s - self.boot_s).max(0.0) * 1000.0).round();
        (ms as u64) as u32
    }

    /// The next sequence number to be sent.
    pub fn next_seq(&self) -> u32 {
        self.seq
    }

    /// Formats the line for a reading of `value` taken at world time `t_s`.
    ///
    /// # Errors
    /// [`FormatError::NonFinite`] for a non-finite `value` (outside a `nan` fault): the
    /// reading is not sent, its sequence number is used up.
    pub fn emit(
        &mut self,
        t_s: f64,
        value: f64,
        faults: LightFaults,
        out: &mut [u8; MAX_OUTPUT_LEN],
    ) -> Result<Emitted, FormatError> {
        let seq = self.seq;
        self.seq = self.seq.wrapping_add(1);
        let ms = self.device_ms(t_s);
        if !faults.freeze {
            self.frozen = None;
        }
        if faults.drop {
            return Ok(Emitted::Nothing);
        }
        if faults.garbage {
            self.rng.fill(&mut out[..GARBAGE_LEN]);
            return Ok(Emitted::Bytes(GARBAGE_LEN));
        }
        let n = if faults.nan {
            let mut body = Body::default();
            write!(body, "LUX,{seq},{ms},nan").map_err(|_| FormatError::InvalidField)?;
            format_frame(body.bytes(), out)?
        } else {
            let value = if faults.freeze { *self.frozen.get_or_insert(value) } else { value };
            format_sample(seq, ms, value, out)?
        };
        Ok(Emitted::Bytes(n))
    }
}

/// A line body being written, in a fixed buffer.
struct Body {
    buf: [u8; MAX_FORMATTED_LEN],
    len: usize,
}

impl Default for Body {
    fn default() -> Self {
        Self { buf: [0; MAX_FORMATTED_LEN], len: 0 }
    }
}

impl Body {
    fn bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }
}

impl Write for Body {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.len + s.len();
        let dst = self.buf.get_mut(self.len..end).ok_or(core::fmt::Error)?;
        dst.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}
