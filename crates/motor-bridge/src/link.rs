//! One Dynamixel 2.0 transaction at a time over a [`Transport`]: send an instruction, wait
//! (bounded) for the status packets it calls for, check id, error byte and length, and count
//! every kind of failure. Nothing here panics or blocks beyond the reply timeout, and the only
//! clock it reads is its transport's ([`Transport::now_ns`]).

use std::io;
use std::time::Duration;

use lightseek_dxl::{EncodeError, Packet, Parser, StatusError, StatusPacket};

use crate::transport::Transport;

/// Largest status parameter block the bridge asks for (the XL430 setup reads are smaller).
pub const MAX_REPLY_DATA: usize = 32;
/// Largest instruction frame the bridge sends (the 24-byte OpenCR write, stuffed).
const TX_CAPACITY: usize = 96;

/// A status packet copied out of the parser.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reply {
    /// Device that answered.
    pub id: u8,
    /// Its error byte.
    pub error: StatusError,
    len: usize,
    data: [u8; MAX_REPLY_DATA],
}

impl Reply {
    fn copy(status: &StatusPacket<'_>) -> Self {
        let mut data = [0u8; MAX_REPLY_DATA];
        let len = status.params.len().min(MAX_REPLY_DATA);
        data[..len].copy_from_slice(&status.params[..len]);
        // A longer packet is reported by its true length so the length check catches it.
        Self { id: status.id, error: status.error, len: status.params.len(), data }
    }

    /// The parameter bytes.
    pub fn data(&self) -> &[u8] {
        &self.data[..self.len.min(MAX_REPLY_DATA)]
    }

    /// Little-endian i32 at `offset` of the data (0 if out of range; lengths are checked first).
    pub fn i32_at(&self, offset: usize) -> i32 {
        let mut b = [0u8; 4];
        if let Some(s) = self.data().get(offset..offset + 4) {
            b.copy_from_slice(s);
        }
        i32::from_le_bytes(b)
    }
}

/// Why a transaction failed.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// Reading or writing the port failed.
    #[error("serial I/O: {0}")]
    Io(#[from] io::Error),
    /// No status packet within the reply timeout.
    #[error("no reply from id {id} within {timeout_ms} ms")]
    Timeout {
        /// The id asked.
        id: u8,
        /// The reply timeout.
        timeout_ms: u64,
    },
    /// Only CRC-damaged packets arrived.
    #[error("reply from id {id} failed its CRC")]
    Crc {
        /// The id asked.
        id: u8,
    },
    /// Only malformed frames arrived (impossible length or id).
    #[error("malformed reply while waiting for id {id}")]
    Malformed {
        /// The id asked.
        id: u8,
    },
    /// A status packet from another device.
    #[error("reply from id {got} where id {expected} was expected")]
    WrongId {
        /// The id asked.
        expected: u8,
        /// The id that answered.
        got: u8,
    },
    /// A status packet with the wrong number of parameter bytes.
    #[error("reply from id {id} has {got} data bytes where {expected} were expected")]
    WrongLength {
        /// The id that answered.
        id: u8,
        /// Data bytes asked for.
        expected: usize,
        /// Data bytes received.
        got: usize,
    },
    /// The device reported an error (or a hardware alert).
    #[error("device id {id} reports {error:?}")]
    Status {
        /// The id that answered.
        id: u8,
        /// Its error byte.
        error: StatusError,
    },
    /// The bridge built an impossible instruction (a bug; reported, not panicked on).
    #[error("cannot encode instruction: {0}")]
    Encode(#[from] EncodeError),
}

impl LinkError {
    /// True for a broken port (hung up, unplugged, closed): worth reopening at once. On a
    /// tty every I/O error but a timeout or interruption means the descriptor is done for
    /// (a hung-up pty or a removed USB device answers EIO forever).
    pub fn is_disconnect(&self) -> bool {
        matches!(self, Self::Io(e) if !matches!(e.kind(), io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted))
    }
}

/// Failure counters, totals since start (they survive reconnects).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Transactions started (instructions sent).
    pub sent: u64,
    /// [`LinkError::Io`].
    pub io_errors: u64,
    /// [`LinkError::Timeout`].
    pub timeouts: u64,
    /// [`LinkError::Crc`].
    pub crc_errors: u64,
    /// [`LinkError::Malformed`].
    pub malformed: u64,
    /// [`LinkError::WrongId`].
    pub wrong_id: u64,
    /// [`LinkError::WrongLength`].
    pub wrong_length: u64,
    /// [`LinkError::Status`].
    pub status_errors: u64,
}

impl LinkStats {
    /// Everything that is neither a CRC error nor a timeout (Health's `serial_errors` slot).
    pub const fn other_errors(&self) -> u64 {
        self.io_errors
            .saturating_add(self.malformed)
            .saturating_add(self.wrong_id)
            .saturating_add(self.wrong_length)
            .saturating_add(self.status_errors)
    }
}

/// A Protocol 2.0 master on one transport.
pub struct Link<T> {
    transport: T,
    parser: Parser<256>,
    tx: [u8; TX_CAPACITY],
    rx: [u8; 256],
    /// Bytes of `rx` not yet fed to the parser (a read can bring the next device's reply).
    rx_pos: usize,
    rx_len: usize,
    reply_timeout: Duration,
    stats: LinkStats,
    last_write_ns: u64,
}

impl<T: Transport> Link<T> {
    /// A link on `transport` that waits at most `reply_timeout` for each status packet.
    pub fn new(transport: T, reply_timeout: Duration) -> Self {
        Self {
            transport,
            parser: Parser::new(),
            tx: [0; TX_CAPACITY],
            rx: [0; 256],
            rx_pos: 0,
            rx_len: 0,
            reply_timeout,
            stats: LinkStats::default(),
            last_write_ns: 0,
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The transport (tests inspect what was written).
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// Swaps in a freshly opened transport, keeping the counters.
    pub fn replace_transport(&mut self, transport: T) -> T {
        self.parser.reset();
        self.rx_pos = 0;
        self.rx_len = 0;
        std::mem::replace(&mut self.transport, transport)
    }

    /// Encodes an instruction with `encode` and sends it (no reply expected: Sync Write).
    pub fn send(&mut self, encode: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>) -> Result<(), LinkError> {
        let n = encode(&mut self.tx)?;
        self.parser.reset();
        self.rx_pos = 0;
        self.rx_len = 0;
        self.stats.sent += 1;
        let result = self.transport.discard_input().and_then(|()| self.transport.write_all(&self.tx[..n]));
        result.map_err(|e| self.count(LinkError::Io(e)))?;
        self.last_write_ns = self.transport.now_ns();
        Ok(())
    }

    /// The transport's clock just after the last instruction's bytes went out (before any reply).
    pub fn last_write_ns(&self) -> u64 {
        self.last_write_ns
    }

    /// Sends an instruction and waits for the one status packet from `id` with `len` data bytes.
    pub fn transact(
        &mut self,
        encode: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>,
        id: u8,
        len: usize,
    ) -> Result<Reply, LinkError> {
        self.send(encode)?;
        self.receive(id, len)
    }

    /// Waits for the next status packet, expected from `id` with `len` data bytes.
    pub fn receive(&mut self, id: u8, len: usize) -> Result<Reply, LinkError> {
        let result = self.receive_unchecked(id).and_then(|reply| check(reply, id, len));
        result.map_err(|e| self.count(e))
    }

    fn receive_unchecked(&mut self, id: u8) -> Result<Reply, LinkError> {
        let start = self.parser.stats();
        let timeout_ns = u64::try_from(self.reply_timeout.as_nanos()).unwrap_or(u64::MAX);
        let deadline = self.transport.now_ns().saturating_add(timeout_ns);
        loop {
            if let Some(reply) = self.next_status() {
                return Ok(reply);
            }
            let now = self.transport.now_ns();
            let stats = self.parser.stats();
            let crc_seen = stats.bad_crc > start.bad_crc;
            // Everything received so far was a damaged frame: no point waiting longer.
            if crc_seen && self.parser.buffered() == 0 {
                return Err(LinkError::Crc { id });
            }
            if now >= deadline {
                return Err(if crc_seen {
                    LinkError::Crc { id }
                } else if stats.malformed + stats.overlong > start.malformed + start.overlong {
                    LinkError::Malformed { id }
                } else {
                    LinkError::Timeout {
                        id,
                        timeout_ms: u64::try_from(self.reply_timeout.as_millis()).unwrap_or(u64::MAX),
                    }
                });
            }
            let n = self.transport.read_timeout(&mut self.rx, Duration::from_nanos(deadline - now))?;
            self.rx_pos = 0;
            self.rx_len = n;
        }
    }

    /// The next complete status packet from what has been read, feeding unread bytes on demand.
    fn next_status(&mut self) -> Option<Reply> {
        loop {
            if let Some(Packet::Status(s)) = self.parser.poll() {
                return Some(Reply::copy(&s));
            }
            let &byte = self.rx.get(self.rx_pos).filter(|_| self.rx_pos < self.rx_len)?;
            self.rx_pos += 1;
            if let Some(Packet::Status(s)) = self.parser.push(byte) {
                return Some(Reply::copy(&s));
            }
        }
    }

    fn count(&mut self, error: LinkError) -> LinkError {
        let s = &mut self.stats;
        match &error {
            LinkError::Io(_) => s.io_errors += 1,
            LinkError::Timeout { .. } => s.timeouts += 1,
            LinkError::Crc { .. } => s.crc_errors += 1,
            LinkError::Malformed { .. } => s.malformed += 1,
            LinkError::WrongId { .. } => s.wrong_id += 1,
            LinkError::WrongLength { .. } => s.wrong_length += 1,
            LinkError::Status { .. } => s.status_errors += 1,
            LinkError::Encode(_) => {}
        }
        error
    }
}

fn check(reply: Reply, id: u8, len: usize) -> Result<Reply, LinkError> {
    if reply.id != id {
        return Err(LinkError::WrongId { expected: id, got: reply.id });
    }
    if reply.error != StatusError::NONE {
        return Err(LinkError::Status { id, error: reply.error });
    }
    if reply.len != len {
        return Err(LinkError::WrongLength { id, expected: len, got: reply.len });
    }
    Ok(reply)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::mem::MemTransport;
    use lightseek_dxl::{DeviceError, instruction, packet::encode_status};

    fn status(id: u8, error: StatusError, params: &[u8]) -> Vec<u8> {
        let mut buf = [0u8; 64];
        match encode_status(&mut buf, id, error, params) {
            Ok(n) => buf[..n].to_vec(),
            Err(e) => panic!("{e}"),
        }
    }

    fn link(replies: Vec<Vec<u8>>) -> Link<MemTransport> {
        let mut replies = replies.into_iter();
        let t = MemTransport::new(Box::new(move |_, _| replies.next().unwrap_or_default()));
        Link::new(t, Duration::from_millis(5))
    }

    fn read_model(l: &mut Link<MemTransport>) -> Result<Reply, LinkError> {
        l.transact(|b| instruction::read(b, 200, 0, 2), 200, 2)
    }

    #[test]
    fn a_good_reply_is_returned_and_the_frame_was_sent() {
        let mut l = link(vec![status(200, StatusError::NONE, &[0x00, 0x50])]);
        l.transport().clock().set(7_000);
        let r = match read_model(&mut l) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
        assert_eq!((r.id, r.data()), (200, &[0x00, 0x50][..]));
        assert_eq!(l.transport().written[0][..12], [0xFF, 0xFF, 0xFD, 0x00, 200, 0x07, 0x00, 0x02, 0, 0, 2, 0]);
        assert_eq!(l.stats(), LinkStats { sent: 1, ..LinkStats::default() });
        assert_eq!(l.last_write_ns(), 7_000, "the transport's clock when the bytes went out");
    }

    #[test]
    fn each_failure_kind_is_classified_and_counted() {
        let mut bad_crc = status(200, StatusError::NONE, &[0x00, 0x50]);
        if let Some(last) = bad_crc.last_mut() {
            *last ^= 0xFF;
        }
        let mut l = link(vec![
            bad_crc,
            vec![],
            status(201, StatusError::NONE, &[0x00, 0x50]),
            status(200, StatusError::NONE, &[0x00]),
            status(200, StatusError::from(DeviceError::Access), &[]),
            b"garbage\xFF\xFF\xFD\x00\x01\xFF\xFF".to_vec(),
        ]);
        assert!(matches!(read_model(&mut l), Err(LinkError::Crc { id: 200 })));
        assert!(matches!(read_model(&mut l), Err(LinkError::Timeout { id: 200, .. })));
        assert!(matches!(read_model(&mut l), Err(LinkError::WrongId { expected: 200, got: 201 })));
        assert!(matches!(read_model(&mut l), Err(LinkError::WrongLength { id: 200, expected: 2, got: 1 })));
        assert!(matches!(read_model(&mut l), Err(LinkError::Status { id: 200, .. })));
        assert!(matches!(read_model(&mut l), Err(LinkError::Malformed { id: 200 })));
        let s = l.stats();
        assert_eq!(
            (s.sent, s.crc_errors, s.timeouts, s.wrong_id, s.wrong_length, s.status_errors, s.malformed),
            (6, 1, 1, 1, 1, 1, 1)
        );
        assert_eq!(s.other_errors(), 4);
    }

    #[test]
    fn a_silent_device_times_out_after_the_reply_timeout_on_the_transports_clock() {
        let mut l = link(vec![]);
        l.transport().clock().set(1_000_000);
        assert!(matches!(read_model(&mut l), Err(LinkError::Timeout { id: 200, timeout_ms: 5 })));
        assert_eq!(l.transport().clock().get(), 6_000_000, "waited exactly 5 ms, in virtual time");
        assert_eq!(l.last_write_ns(), 1_000_000);
    }

    #[test]
    fn two_replies_in_one_read_are_both_delivered_in_order() {
        let mut both = status(1, StatusError::NONE, &[1, 0, 0, 0]);
        both.extend(status(2, StatusError::NONE, &[2, 0, 0, 0]));
        let mut l = link(vec![both]);
        let r = l
            .send(|b| instruction::sync_read(b, 128, 4, &[1, 2]))
            .and_then(|()| l.receive(1, 4))
            .and_then(|a| l.receive(2, 4).map(|b| (a, b)));
        match r {
            Ok((a, b)) => assert_eq!((a.i32_at(0), b.i32_at(0)), (1, 2)),
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn write_failures_are_io_errors_and_disconnects() {
        let mut l = link(vec![]);
        let mut t = MemTransport::new(Box::new(|_, _| vec![]));
        t.fail_writes = Some(io::ErrorKind::BrokenPipe);
        l.replace_transport(t);
        match read_model(&mut l) {
            Err(e) => assert!(e.is_disconnect(), "{e}"),
            Ok(_) => panic!("write to a broken port succeeded"),
        }
        assert_eq!(l.stats().io_errors, 1);
    }
}
