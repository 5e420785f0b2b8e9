//! A fixed-capacity send queue in front of a non-blocking pty (or any serial link), so the world loop never
//! blocks and never splits a line or packet: a unit is queued whole or dropped whole.

use crate::pty::Pty;

/// Bytes waiting to be written, at most `capacity`, allocated once.
#[derive(Debug)]
pub struct Outbox {
    buf: Vec<u8>,
    capacity: usize,
}

impl Outbox {
    /// An empty queue holding at most `capacity` bytes.
    pub fn new(capacity: usize) -> Self {
        Self { buf: Vec::with_capacity(capacity), capacity }
    }

    /// Queues `unit` if it fits entirely; false (nothing queued) otherwise.
    pub fn push(&mut self, unit: &[u8]) -> bool {
        if self.buf.len() + unit.len() > self.capacity {
            return false;
        }
        self.buf.extend_from_slice(unit);
        true
    }

    /// Bytes waiting.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// Nothing waiting.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// Drops everything waiting (the reader went away).
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Writes as much as the pty takes now; returns the bytes written.
    pub fn flush(&mut self, pty: &Pty) -> std::io::Result<usize> {
        self.flush_to(|bytes| pty.write_now(bytes))
    }

    /// Hands what is waiting to `write` (which takes a prefix of it: how many bytes, 0 when
    /// full) and drops what it took; returns the bytes written.
    pub fn flush_to<E>(&mut self, write: impl FnOnce(&[u8]) -> Result<usize, E>) -> Result<usize, E> {
        if self.buf.is_empty() {
            return Ok(0);
        }
        let n = write(&self.buf)?.min(self.buf.len());
        self.buf.drain(..n);
        Ok(n)
    }
}
