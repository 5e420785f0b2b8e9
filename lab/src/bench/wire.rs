//! The 48 bytes of a [`LightSample`] as the socket baseline carries them, and the marks that
//! tell a wake-up peer what a message is for.

use lightseek_bus::{LightFlags, LightSample};

/// Bytes of one message: exactly a `LightSample`.
pub(crate) const MESSAGE_BYTES: usize = core::mem::size_of::<LightSample>();

/// What a message asks of the peer, carried in `LightSample::value`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mark {
    /// Warm-up: connect, fault pages in, do not record.
    Warmup,
    /// Record this message's latency.
    Measure,
    /// Report and exit.
    Stop,
}

impl Mark {
    pub(crate) fn value(self) -> f64 {
        match self {
            Mark::Warmup => 0.0,
            Mark::Measure => 1.0,
            Mark::Stop => 2.0,
        }
    }

    pub(crate) fn from_value(v: f64) -> Mark {
        if v == 1.0 {
            Mark::Measure
        } else if v == 2.0 {
            Mark::Stop
        } else {
            Mark::Warmup
        }
    }
}

/// A sample stamped now (`t_read_ns`) with its mark.
pub(crate) fn stamped(mark: Mark, device_seq: u32, now_ns: u64) -> LightSample {
    LightSample { t_read_ns: now_ns, device_seq, value: mark.value(), ..LightSample::zeroed() }
}

/// The sample's fields, little-endian in layout order (docs/bus.md).
pub(crate) fn encode(s: &LightSample) -> [u8; MESSAGE_BYTES] {
    let mut b = [0u8; MESSAGE_BYTES];
    b[0..8].copy_from_slice(&s.seq.to_le_bytes());
    b[8..16].copy_from_slice(&s.t_read_ns.to_le_bytes());
    b[16..20].copy_from_slice(&s.device_seq.to_le_bytes());
    b[20..24].copy_from_slice(&s.device_ms.to_le_bytes());
    b[24..32].copy_from_slice(&s.value.to_le_bytes());
    b[32..36].copy_from_slice(&s.flags.bits().to_le_bytes());
    b[36..40].copy_from_slice(&s._pad.to_le_bytes());
    b[40..48].copy_from_slice(&s.t_publish_ns.to_le_bytes());
    b
}

/// Inverse of [`encode`].
pub(crate) fn decode(b: &[u8; MESSAGE_BYTES]) -> LightSample {
    let u64_at = |i: usize| {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[i..i + 8]);
        u64::from_le_bytes(a)
    };
    let u32_at = |i: usize| {
        let mut a = [0u8; 4];
        a.copy_from_slice(&b[i..i + 4]);
        u32::from_le_bytes(a)
    };
    LightSample {
        seq: u64_at(0),
        t_read_ns: u64_at(8),
        device_seq: u32_at(16),
        device_ms: u32_at(20),
        value: f64::from_bits(u64_at(24)),
        flags: LightFlags::from_bits_retain(u32_at(32)),
        _pad: u32_at(36),
        t_publish_ns: u64_at(40),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_decode_round_trip() {
        let mut s = stamped(Mark::Measure, 7, 123_456_789);
        s.seq = 42;
        s.device_ms = 99;
        s.flags = LightFlags::AFTER_GAP;
        let b = encode(&s);
        assert_eq!(&b[8..16], &123_456_789u64.to_le_bytes());
        assert_eq!(decode(&b), s);
    }

    #[test]
    fn marks_survive_the_value_field() {
        for m in [Mark::Warmup, Mark::Measure, Mark::Stop] {
            assert_eq!(Mark::from_value(stamped(m, 0, 1).value), m);
        }
        assert_eq!(Mark::from_value(f64::NAN), Mark::Warmup);
    }
}
