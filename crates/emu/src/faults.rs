//! The one fault model of the emulated motor devices: how their status replies are spoiled
//! (tb3-sim's `--faults` schedule and the bridge tests both set it). The device itself
//! still acts on every instruction; only what goes back to the host changes.

use lightseek_dxl::crc::crc16;
use lightseek_dxl::{DeviceError, EncodeError, MAX_ID, StatusError, packet::encode_status};

/// The reply faults in force; any combination may be on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct MotorFaults {
    /// Each status packet's CRC is corrupted.
    pub bad_crc: bool,
    /// No status packets at all (a hung or unplugged device).
    pub silent: bool,
    /// Each status packet comes from the next id (with a valid CRC).
    pub wrong_id: bool,
    /// Each status packet reports "result fail" and carries no data.
    pub status_error: bool,
}

impl MotorFaults {
    /// Replies untouched.
    pub const NONE: MotorFaults = MotorFaults { bad_crc: false, silent: false, wrong_id: false, status_error: false };
    /// Only [`Self::bad_crc`].
    pub const BAD_CRC: MotorFaults = MotorFaults { bad_crc: true, ..Self::NONE };
    /// Only [`Self::silent`].
    pub const SILENT: MotorFaults = MotorFaults { silent: true, ..Self::NONE };
    /// Only [`Self::wrong_id`].
    pub const WRONG_ID: MotorFaults = MotorFaults { wrong_id: true, ..Self::NONE };
    /// Only [`Self::status_error`].
    pub const STATUS_ERROR: MotorFaults = MotorFaults { status_error: true, ..Self::NONE };

    /// True if any fault is on.
    pub fn any(&self) -> bool {
        *self != Self::NONE
    }

    /// Writes into `out` what the host receives for the status packets `reply` (as the
    /// responder encoded them); returns its length (0 when silent).
    ///
    /// # Errors
    /// [`EncodeError::BufferTooSmall`] if `out` cannot hold the result.
    pub fn apply(&self, reply: &[u8], out: &mut [u8]) -> Result<usize, EncodeError> {
        if self.silent {
            return Ok(0);
        }
        let too_small = EncodeError::BufferTooSmall { capacity: out.len() };
        let mut len = 0;
        for frame in Frames(reply) {
            let rest = out.get_mut(len..).ok_or(too_small)?;
            let n = if self.status_error {
                encode_status(rest, frame[4], StatusError::from(DeviceError::ResultFail), &[])?
            } else {
                let dst = rest.get_mut(..frame.len()).ok_or(too_small)?;
                dst.copy_from_slice(frame);
                frame.len()
            };
            if let Some(written) = out.get_mut(len..len + n) {
                self.spoil(written);
            }
            len += n;
        }
        Ok(len)
    }

    /// The wrong-id and CRC faults on one frame.
    fn spoil(&self, frame: &mut [u8]) {
        if frame.len() < 10 {
            return;
        }
        let crc_at = frame.len() - 2;
        if self.wrong_id {
            let id = frame[4];
            frame[4] = if id >= MAX_ID { 1 } else { id + 1 };
            let crc = crc16(&frame[..crc_at]).to_le_bytes();
            frame[crc_at..].copy_from_slice(&crc);
        }
        if self.bad_crc {
            frame[crc_at] ^= 0x5A;
        }
    }
}

/// The frames of a well-formed status burst, by their length fields; a truncated tail ends it.
struct Frames<'a>(&'a [u8]);

impl<'a> Iterator for Frames<'a> {
    type Item = &'a [u8];
    fn next(&mut self) -> Option<&'a [u8]> {
        let header = self.0.get(..7)?;
        let len = 7 + usize::from(u16::from_le_bytes([header[5], header[6]]));
        let frame = self.0.get(..len)?;
        self.0 = &self.0[len..];
        Some(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_dxl::{Packet, Parser};

    fn two_statuses() -> Vec<u8> {
        let mut buf = [0u8; 64];
        let mut v = Vec::new();
        let n = encode_status(&mut buf, 1, StatusError::NONE, &[1, 2, 3, 4]).unwrap_or(0);
        v.extend_from_slice(&buf[..n]);
        let n = encode_status(&mut buf, 2, StatusError::NONE, &[5, 6, 7, 8]).unwrap_or(0);
        v.extend_from_slice(&buf[..n]);
        v
    }

    /// (id, error byte, params) of each valid status, and the bad-CRC count.
    fn decode(bytes: &[u8]) -> (Vec<(u8, u8, Vec<u8>)>, u64) {
        let mut parser: Parser<256> = Parser::new();
        let mut out = Vec::new();
        parser.push_slice(bytes, |p| {
            if let Packet::Status(s) = p {
                out.push((s.id, s.error.byte(), s.params.to_vec()));
            }
        });
        (out, parser.stats().bad_crc)
    }

    fn spoiled(faults: MotorFaults) -> (Vec<(u8, u8, Vec<u8>)>, u64) {
        let mut out = [0u8; 128];
        let n = faults.apply(&two_statuses(), &mut out).unwrap();
        decode(&out[..n])
    }

    #[test]
    fn no_fault_passes_every_frame() {
        assert_eq!(spoiled(MotorFaults::NONE), (vec![(1, 0, vec![1, 2, 3, 4]), (2, 0, vec![5, 6, 7, 8])], 0));
        assert!(!MotorFaults::NONE.any() && MotorFaults::SILENT.any());
    }

    #[test]
    fn wrong_id_keeps_a_valid_crc_and_bad_crc_breaks_every_frame() {
        assert_eq!(spoiled(MotorFaults::WRONG_ID), (vec![(2, 0, vec![1, 2, 3, 4]), (3, 0, vec![5, 6, 7, 8])], 0));
        assert_eq!(spoiled(MotorFaults::BAD_CRC), (vec![], 2));
    }

    #[test]
    fn silent_sends_nothing_and_status_error_drops_the_data() {
        let mut out = [0u8; 128];
        assert_eq!(MotorFaults::SILENT.apply(&two_statuses(), &mut out), Ok(0));
        let fail = DeviceError::ResultFail.number();
        assert_eq!(spoiled(MotorFaults::STATUS_ERROR), (vec![(1, fail, vec![]), (2, fail, vec![])], 0));
        let both = MotorFaults { status_error: true, wrong_id: true, ..MotorFaults::NONE };
        assert_eq!(spoiled(both), (vec![(2, fail, vec![]), (3, fail, vec![])], 0));
    }

    #[test]
    fn a_small_buffer_is_an_error_not_a_panic() {
        let mut out = [0u8; 20];
        assert!(matches!(MotorFaults::NONE.apply(&two_statuses(), &mut out), Err(EncodeError::BufferTooSmall { .. })));
    }
}
