//! Waiting for input on a serial port or pty without the kernel's unbounded wait.
//!
//! Linux's tty layer moves received bytes into the line discipline in a kernel worker
//! (`flush_to_ldisc`, on the normal-priority `events_unbound` workqueue). When no input is
//! there yet, `poll()` and `read()` on the tty first wait for that worker to finish
//! (`n_tty_poll` and `n_tty_read` call `tty_buffer_flush_work`): uninterruptibly, and
//! whatever timeout was asked for. On a loaded machine that worker can wait for a CPU for
//! seconds, and a process stuck there sends no heartbeat, no health and no log line, even at
//! SCHED_FIFO (docs/reliability.md, "The silent hang"). [`InputWait`] never calls either
//! without input: it asks `TIOCINQ` (which does not wait for the worker) and sleeps in
//! `epoll_wait`, edge-triggered on input only, which honours its timeout; the bytes are read
//! once `TIOCINQ` counts them, and that read does not wait either.

use std::io;
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::time::Duration;

use rustix::event::epoll::{self, CreateFlags, Event, EventData, EventFlags};
use rustix::event::{PollFd, PollFlags, poll};
use rustix::fs::{OFlags, fcntl_getfl, fcntl_setfl};
use rustix::io::{Errno, ioctl_fionread};
use rustix::time::Timespec;

use crate::clock::monotonic_ns;

/// The longest single sleep: an input edge the epoll set missed costs at most this.
const MAX_SLEEP: Duration = Duration::from_millis(5);

/// What [`InputWait::wait`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// Bytes are in the line discipline: a read returns them at once.
    Ready,
    /// The other end hung up or the device failed: a read reports how.
    Closed,
    /// Nothing within the timeout.
    TimedOut,
}

/// An epoll set watching one tty for input.
#[derive(Debug)]
pub struct InputWait {
    epoll: OwnedFd,
    /// A duplicate of the watched descriptor (the same open tty), so the set needs no
    /// lifetime tied to whoever owns the port.
    tty: OwnedFd,
}

impl InputWait {
    /// Watches `fd`'s tty, through a duplicate descriptor of its own.
    ///
    /// # Errors
    /// `fd` could not be duplicated, the epoll set not created or the tty not added to it.
    pub fn new(fd: BorrowedFd<'_>) -> io::Result<Self> {
        let tty = fd.try_clone_to_owned()?;
        let epoll = epoll::create(CreateFlags::CLOEXEC)?;
        // Input edges only: an output wake-up (the far end draining what was written) must not
        // make epoll_wait re-poll the tty with no input, which would wait for the worker.
        epoll::add(&epoll, &tty, EventData::new_u64(0), EventFlags::IN | EventFlags::RDHUP | EventFlags::ET)?;
        Ok(Self { epoll, tty })
    }

    /// Bytes received and not read yet (`TIOCINQ`, which Linux also names `FIONREAD`).
    ///
    /// # Errors
    /// The ioctl failed (the descriptor is not a tty, or the device is gone).
    pub fn pending(&self) -> io::Result<usize> {
        Ok(usize::try_from(ioctl_fionread(&self.tty)?).unwrap_or(usize::MAX))
    }

    /// Waits at most `timeout` for input, returning early when bytes are there or the port
    /// closed. A `timeout` of zero only looks.
    ///
    /// # Errors
    /// `epoll_wait` failed other than by a signal.
    pub fn wait(&self, timeout: Duration) -> io::Result<Input> {
        let deadline_ns = monotonic_ns().saturating_add(u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX));
        loop {
            match self.pending() {
                Ok(0) => {}
                Ok(_) => return Ok(Input::Ready),
                // A hung-up tty answers every ioctl with EIO: the read says what happened.
                Err(_) => return Ok(Input::Closed),
            }
            let left_ns = deadline_ns.saturating_sub(monotonic_ns());
            if left_ns == 0 {
                return Ok(Input::TimedOut);
            }
            // ppoll on the epoll descriptor sleeps to the nanosecond (epoll_wait counts whole
            // milliseconds, too coarse for a 1 kHz loop); it reports only what the set saw,
            // then epoll_wait(0) takes the event, which re-arms the edge.
            let sleep_ns = left_ns.min(u64::try_from(MAX_SLEEP.as_nanos()).unwrap_or(u64::MAX));
            let ts = Timespec {
                tv_sec: i64::try_from(sleep_ns / 1_000_000_000).unwrap_or(0),
                tv_nsec: i64::try_from(sleep_ns % 1_000_000_000).unwrap_or(0),
            };
            let mut fds = [PollFd::new(&self.epoll, PollFlags::IN)];
            match poll(&mut fds, Some(&ts)) {
                Ok(0) | Err(Errno::INTR) => continue,
                Ok(_) => {}
                Err(e) => return Err(e.into()),
            }
            let mut events = [Event { flags: EventFlags::empty(), data: EventData::new_u64(0) }];
            let now = Timespec { tv_sec: 0, tv_nsec: 0 };
            let hangup = EventFlags::HUP | EventFlags::ERR | EventFlags::RDHUP;
            match epoll::wait(&self.epoll, &mut events, Some(&now)) {
                // `Event` is packed on x86_64: its flags are copied out, not borrowed.
                Ok(n) if n > 0 && { events[0].flags }.intersects(hangup) => {
                    // Bytes may still be queued before the hang-up: those first.
                    return Ok(if self.pending().is_ok_and(|n| n > 0) { Input::Ready } else { Input::Closed });
                }
                Ok(_) | Err(Errno::INTR) => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
}

/// Makes `fd`'s writes non-blocking, for [`write_all`].
///
/// # Errors
/// fcntl failed.
pub fn set_nonblocking(fd: impl AsFd) -> io::Result<()> {
    let flags = fcntl_getfl(&fd)?;
    Ok(fcntl_setfl(&fd, flags | OFlags::NONBLOCK)?)
}

/// Writes every byte to a non-blocking tty `fd` ([`set_nonblocking`]) without poll(), which
/// on a tty waits for the input worker when a reply is on its way. A full output buffer is
/// retried every 200 us for at most `timeout`, then `TimedOut`.
///
/// # Errors
/// The write failed, or the buffer stayed full for `timeout`.
pub fn write_all(fd: impl AsFd, bytes: &[u8], timeout: Duration) -> io::Result<()> {
    let deadline_ns = monotonic_ns().saturating_add(u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX));
    let mut rest = bytes;
    while !rest.is_empty() {
        match rustix::io::write(&fd, rest) {
            Ok(n) => rest = rest.get(n..).unwrap_or_default(),
            Err(Errno::INTR) => {}
            Err(Errno::AGAIN) if monotonic_ns() < deadline_ns => std::thread::sleep(Duration::from_micros(200)),
            Err(Errno::AGAIN) => return Err(io::ErrorKind::TimedOut.into()),
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}
