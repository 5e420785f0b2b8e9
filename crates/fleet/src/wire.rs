//! The fleet message, version 1: 64 bytes, little-endian, encoded field by field (it crosses
//! machines, compilers and lightseek versions, so it is not a `repr(C)` cast). The layout and
//! the rules are docs/fleet.md's "The fleet message"; a receiver builds a [`FleetMessage`]
//! only through [`FleetMessage::decode`], which checks every rule.

use core::f32::consts::PI;

/// The version this crate writes and the only one it accepts.
pub const VERSION: u16 = 1;
/// Encoded length of a version-1 message.
pub const MESSAGE_LEN: usize = 64;
/// Largest `|x_m|`, `|y_m|` accepted: a field of 2 km across.
pub const MAX_COORD_M: f32 = 1000.0;

/// The `flags` byte.
pub mod flags {
    /// The robot reports the source found.
    pub const SOURCE_FOUND: u8 = 1 << 0;
    /// The robot's light input is stale.
    pub const STALE_INPUT: u8 = 1 << 1;
    /// The position is in the shared frame (cleared after a daemon restart until the robot
    /// is placed again).
    pub const POSITION_VALID: u8 = 1 << 2;
    /// The gradient and covariance may be used.
    pub const ESTIMATE_VALID: u8 = 1 << 3;
    /// Every bit version 1 defines.
    pub const KNOWN: u8 = SOURCE_FOUND | STALE_INPUT | POSITION_VALID | ESTIMATE_VALID;
}

/// One robot's state as it crosses the network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetMessage {
    /// The sender's id (1-65535); equals the id in its key.
    pub robot_id: u16,
    /// The sender daemon's operating mode code (`OperatingMode`; 0 unknown).
    pub mode: u8,
    /// [`flags`] bits.
    pub flags: u8,
    /// +1 per message from 1; with `boot` it tells a restart from loss.
    pub seq: u32,
    /// Drawn at random when the sender's link starts.
    pub boot: u32,
    /// CLOCK_REALTIME of the light sample the message describes.
    pub t_unix_ns: u64,
    /// The sensor point in the shared frame, x.
    pub x_m: f32,
    /// The sensor point in the shared frame, y.
    pub y_m: f32,
    /// Heading in the shared frame, (-pi, pi].
    pub heading_rad: f32,
    /// How far the position may be off (the sender's drift bound).
    pub pos_bound_m: f32,
    /// The raw light reading at (`x_m`, `y_m`).
    pub light: f32,
    /// The gradient estimate in the shared frame, x.
    pub grad_x: f32,
    /// The gradient estimate in the shared frame, y.
    pub grad_y: f32,
    /// The gradient's covariance, xx.
    pub p_xx: f32,
    /// The gradient's covariance, xy.
    pub p_xy: f32,
    /// The gradient's covariance, yy.
    pub p_yy: f32,
}

/// Why bytes are not a valid version-1 message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// Not 64 bytes.
    #[error("a fleet message is {MESSAGE_LEN} bytes, this one {len}")]
    Length {
        /// The length received.
        len: usize,
    },
    /// Another version.
    #[error("fleet message version {found}, this link speaks {VERSION}")]
    Version {
        /// The version field.
        found: u16,
    },
    /// Robot id 0.
    #[error("robot id 0 is not an id")]
    ZeroId,
    /// Sequence number 0 (they start at 1).
    #[error("sequence number 0 (they start at 1)")]
    ZeroSeq,
    /// Bits outside version 1's flags, or a reserved field not 0.
    #[error("`{field}` has bits version 1 does not define")]
    Reserved {
        /// `flags` or `reserved`.
        field: &'static str,
    },
    /// A float is NaN or infinite.
    #[error("`{field}` is not finite")]
    NonFinite {
        /// The field.
        field: &'static str,
    },
    /// A float outside its range.
    #[error("`{field}` is out of range")]
    OutOfRange {
        /// The field.
        field: &'static str,
    },
    /// The covariance is not symmetric positive semi-definite.
    #[error("the covariance is not positive semi-definite")]
    Covariance,
}

impl FleetMessage {
    /// The 64 bytes on the wire.
    pub fn encode(&self) -> [u8; MESSAGE_LEN] {
        let mut b = [0u8; MESSAGE_LEN];
        b[0..2].copy_from_slice(&VERSION.to_le_bytes());
        b[2..4].copy_from_slice(&self.robot_id.to_le_bytes());
        b[4] = self.mode;
        b[5] = self.flags;
        b[8..12].copy_from_slice(&self.seq.to_le_bytes());
        b[12..16].copy_from_slice(&self.boot.to_le_bytes());
        b[16..24].copy_from_slice(&self.t_unix_ns.to_le_bytes());
        for (i, v) in self.floats().iter().enumerate() {
            let at = 24 + 4 * i;
            b[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
        b
    }

    /// Parses and validates received bytes: the length, the version, a non-zero id and
    /// sequence number, no undefined flag bits, every float finite and in range, the
    /// covariance positive semi-definite.
    pub fn decode(bytes: &[u8]) -> Result<Self, WireError> {
        let b: &[u8; MESSAGE_LEN] = bytes.try_into().map_err(|_| WireError::Length { len: bytes.len() })?;
        let u16_at = |at: usize| u16::from_le_bytes([b[at], b[at + 1]]);
        let u32_at = |at: usize| u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
        let f32_at = |i: usize| f32::from_le_bytes([b[24 + 4 * i], b[25 + 4 * i], b[26 + 4 * i], b[27 + 4 * i]]);
        let version = u16_at(0);
        if version != VERSION {
            return Err(WireError::Version { found: version });
        }
        let mut t = [0u8; 8];
        t.copy_from_slice(&b[16..24]);
        let m = FleetMessage {
            robot_id: u16_at(2),
            mode: b[4],
            flags: b[5],
            seq: u32_at(8),
            boot: u32_at(12),
            t_unix_ns: u64::from_le_bytes(t),
            x_m: f32_at(0),
            y_m: f32_at(1),
            heading_rad: f32_at(2),
            pos_bound_m: f32_at(3),
            light: f32_at(4),
            grad_x: f32_at(5),
            grad_y: f32_at(6),
            p_xx: f32_at(7),
            p_xy: f32_at(8),
            p_yy: f32_at(9),
        };
        if u16_at(6) != 0 {
            return Err(WireError::Reserved { field: "reserved" });
        }
        m.validate()?;
        Ok(m)
    }

    /// The rules [`Self::decode`] applies to the fields.
    pub fn validate(&self) -> Result<(), WireError> {
        if self.robot_id == 0 {
            return Err(WireError::ZeroId);
        }
        if self.seq == 0 {
            return Err(WireError::ZeroSeq);
        }
        if self.flags & !flags::KNOWN != 0 {
            return Err(WireError::Reserved { field: "flags" });
        }
        for (v, field) in self.floats().iter().zip(FLOAT_NAMES) {
            if !v.is_finite() {
                return Err(WireError::NonFinite { field });
            }
        }
        let out = |field| Err(WireError::OutOfRange { field });
        if self.x_m.abs() > MAX_COORD_M {
            return out("x_m");
        }
        if self.y_m.abs() > MAX_COORD_M {
            return out("y_m");
        }
        if !(-PI..=PI).contains(&self.heading_rad) {
            return out("heading_rad");
        }
        if self.pos_bound_m < 0.0 {
            return out("pos_bound_m");
        }
        if self.light < 0.0 {
            return out("light");
        }
        // 2x2 symmetric PSD: both diagonals and the determinant non-negative (a rounding
        // margin of 1e-6 relative, as f32 carries ~7 digits).
        let det = self.p_xx * self.p_yy - self.p_xy * self.p_xy;
        if self.p_xx < 0.0 || self.p_yy < 0.0 || det < -1e-6 * self.p_xx * self.p_yy {
            return Err(WireError::Covariance);
        }
        Ok(())
    }

    fn floats(&self) -> [f32; 10] {
        [
            self.x_m,
            self.y_m,
            self.heading_rad,
            self.pos_bound_m,
            self.light,
            self.grad_x,
            self.grad_y,
            self.p_xx,
            self.p_xy,
            self.p_yy,
        ]
    }

    /// True if `bit` (one of [`flags`]) is set.
    pub fn has(&self, bit: u8) -> bool {
        self.flags & bit != 0
    }
}

const FLOAT_NAMES: [&str; 10] =
    ["x_m", "y_m", "heading_rad", "pos_bound_m", "light", "grad_x", "grad_y", "p_xx", "p_xy", "p_yy"];

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> FleetMessage {
        FleetMessage {
            robot_id: 3,
            mode: 2,
            flags: flags::POSITION_VALID | flags::ESTIMATE_VALID,
            seq: 7,
            boot: 0xdead_beef,
            t_unix_ns: 1_766_534_400_123_456_789,
            x_m: 2.5,
            y_m: -0.5,
            heading_rad: 3.0,
            pos_bound_m: 0.04,
            light: 212.5,
            grad_x: -0.8,
            grad_y: 0.1,
            p_xx: 0.02,
            p_xy: -0.001,
            p_yy: 0.03,
        }
    }

    #[test]
    fn round_trips_and_has_the_documented_layout() {
        let m = sample();
        let b = m.encode();
        assert_eq!(FleetMessage::decode(&b), Ok(m));
        // docs/fleet.md's offsets: version 0, id 2, mode 4, flags 5, seq 8, boot 12, time 16,
        // x 24, the covariance's yy last at 60.
        assert_eq!(&b[0..2], &[1, 0]);
        assert_eq!(&b[2..4], &[3, 0]);
        assert_eq!((b[4], b[5]), (2, 0x0c));
        assert_eq!(&b[8..12], &[7, 0, 0, 0]);
        assert_eq!(&b[12..16], &0xdead_beef_u32.to_le_bytes());
        assert_eq!(&b[16..24], &1_766_534_400_123_456_789_u64.to_le_bytes());
        assert_eq!(&b[24..28], &2.5f32.to_le_bytes());
        assert_eq!(&b[60..64], &0.03f32.to_le_bytes());
    }

    #[test]
    fn every_rule_refuses_with_its_reason() {
        let good = sample().encode();
        assert_eq!(FleetMessage::decode(&good[..63]), Err(WireError::Length { len: 63 }));
        let mut long = [0u8; 65];
        long[..64].copy_from_slice(&good);
        assert_eq!(FleetMessage::decode(&long), Err(WireError::Length { len: 65 }));
        let edit = |f: &dyn Fn(&mut [u8; 64])| {
            let mut b = good;
            f(&mut b);
            FleetMessage::decode(&b)
        };
        assert_eq!(edit(&|b| b[0] = 2), Err(WireError::Version { found: 2 }));
        assert_eq!(edit(&|b| b[2..4].copy_from_slice(&[0, 0])), Err(WireError::ZeroId));
        assert_eq!(edit(&|b| b[8..12].copy_from_slice(&[0; 4])), Err(WireError::ZeroSeq));
        assert_eq!(edit(&|b| b[5] = 0x10), Err(WireError::Reserved { field: "flags" }));
        assert_eq!(edit(&|b| b[6] = 1), Err(WireError::Reserved { field: "reserved" }));
        assert_eq!(
            edit(&|b| b[28..32].copy_from_slice(&f32::NAN.to_le_bytes())),
            Err(WireError::NonFinite { field: "y_m" })
        );
        assert_eq!(
            edit(&|b| b[24..28].copy_from_slice(&1000.5f32.to_le_bytes())),
            Err(WireError::OutOfRange { field: "x_m" })
        );
        assert_eq!(
            edit(&|b| b[32..36].copy_from_slice(&3.2f32.to_le_bytes())),
            Err(WireError::OutOfRange { field: "heading_rad" })
        );
        assert_eq!(
            edit(&|b| b[36..40].copy_from_slice(&(-0.1f32).to_le_bytes())),
            Err(WireError::OutOfRange { field: "pos_bound_m" })
        );
        assert_eq!(
            edit(&|b| b[40..44].copy_from_slice(&(-1f32).to_le_bytes())),
            Err(WireError::OutOfRange { field: "light" })
        );
        // |p_xy| > sqrt(p_xx p_yy): not a covariance.
        assert_eq!(edit(&|b| b[56..60].copy_from_slice(&0.05f32.to_le_bytes())), Err(WireError::Covariance));
        assert_eq!(edit(&|b| b[52..56].copy_from_slice(&(-0.01f32).to_le_bytes())), Err(WireError::Covariance));
    }

    #[test]
    fn no_byte_pattern_panics() {
        // A cheap sweep of the decoder (the fuzz target covers it properly): every single-byte
        // value at every offset of a good message.
        let good = sample().encode();
        for at in 0..MESSAGE_LEN {
            for v in 0..=255u8 {
                let mut b = good;
                b[at] = v;
                if let Ok(m) = FleetMessage::decode(&b) {
                    assert_eq!(m.encode(), b);
                }
            }
        }
    }
}
