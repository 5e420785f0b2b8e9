//! Pseudo-terminals behind symlinks: the fake devices' "serial ports".
//!
//! The simulator keeps only the master side open. The slave is closed right after creation,
//! so the kernel tells us (POLLHUP on the master) whether a reader has the port open: a real
//! USB serial device's output is lost while nobody listens, and so is ours. The symlink is
//! switched atomically (new link, then rename over the old one), so a reader never sees a
//! half-made port, and an existing non-symlink file is never replaced.

use std::cell::Cell;
use std::io;
use std::os::fd::{AsFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::Duration;

use lightseek_runtime::monotonic_ns;
use lightseek_runtime::pty::{open_pty, set_raw};
use lightseek_runtime::tty::{Input, InputWait, set_nonblocking};
use rustix::event::{PollFd, PollFlags, poll};
use rustix::io::Errno;
use rustix::termios::{QueueSelector, tcflush};
use rustix::time::Timespec;

pub use crate::link::ReaderChange;

/// Why a port could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum PtyError {
    /// PATH exists and is not a symlink: we never overwrite a real file or device.
    #[error("refusing to replace {path}: it exists and is not a symlink")]
    NotASymlink {
        /// The port path.
        path: PathBuf,
    },
    /// The pseudo-terminal could not be created or configured.
    #[error("cannot create a pseudo-terminal for {path}: {source}")]
    Create {
        /// The port path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The symlink could not be created or replaced.
    #[error("cannot point {path} at {target}: {source}")]
    Link {
        /// The port path.
        path: PathBuf,
        /// The pty slave it should point at.
        target: PathBuf,
        /// What the system said.
        source: io::Error,
    },
}

/// A reader that wrote within this long is there: no need to ask the kernel.
const RECENT_INPUT_NS: u64 = 100_000_000;

/// The master side of one pseudo-terminal.
///
/// Nothing here calls poll() or read() on the master while it has no input: either would first
/// wait, uninterruptibly and past any timeout, for the kernel worker that moves the reader's
/// bytes in (`lightseek_runtime::tty`); on a loaded machine that stalled the whole world loop.
#[derive(Debug)]
pub struct Pty {
    master: OwnedFd,
    slave_path: PathBuf,
    input: InputWait,
    /// When bytes were last read from the reader.
    last_input_ns: Cell<u64>,
}

impl Pty {
    /// A new raw, non-blocking pty; `for_path` only names it in errors.
    pub fn open(for_path: &Path) -> Result<Self, PtyError> {
        let create = || -> io::Result<Self> {
            let pair = open_pty()?;
            set_raw(pair.master.as_fd())?;
            set_nonblocking(&pair.master)?;
            let input = InputWait::new(pair.master.as_fd())?;
            // The slave closes here; see the module comment.
            drop(pair.slave);
            Ok(Self { master: pair.master, slave_path: pair.slave_path, input, last_input_ns: Cell::new(0) })
        };
        create().map_err(|source| PtyError::Create { path: for_path.to_owned(), source })
    }

    /// `/dev/pts/N`.
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }

    /// True if some process has the slave side open. A reader that wrote within the last
    /// 100 ms is taken as present without a poll, which could wait for its bytes in flight.
    pub fn reader_present(&self) -> bool {
        let talked = monotonic_ns().saturating_sub(self.last_input_ns.get()) < RECENT_INPUT_NS;
        if talked && self.input.pending().is_ok_and(|n| n == 0) {
            return true;
        }
        let mut fds = [PollFd::new(&self.master, PollFlags::OUT)];
        match poll(&mut fds, Some(&Timespec { tv_sec: 0, tv_nsec: 0 })) {
            Ok(_) => !fds[0].revents().contains(PollFlags::HUP),
            Err(_) => false,
        }
    }

    /// Writes what the pty accepts now; 0 when it is full.
    pub fn write_now(&self, bytes: &[u8]) -> io::Result<usize> {
        match rustix::io::write(&self.master, bytes) {
            Ok(n) => Ok(n),
            Err(Errno::AGAIN) => Ok(0),
            Err(e) => Err(e.into()),
        }
    }

    /// Waits up to `timeout_ns` for bytes to read; false on timeout. Without a reader the
    /// master reports a hang-up at once, so it then sleeps out the timeout.
    pub fn wait_readable(&self, timeout_ns: u64) -> io::Result<bool> {
        match self.input.wait(Duration::from_nanos(timeout_ns))? {
            Input::Ready => Ok(true),
            Input::TimedOut => Ok(false),
            Input::Closed => {
                std::thread::sleep(Duration::from_nanos(timeout_ns));
                Ok(false)
            }
        }
    }

    /// Reads what is there now (at most what `TIOCINQ` counts); 0 when nothing is or no
    /// reader has the slave open.
    pub fn read_now(&self, buf: &mut [u8]) -> io::Result<usize> {
        let pending = match self.input.pending() {
            Ok(0) | Err(_) => return Ok(0),
            Ok(n) => n.min(buf.len()),
        };
        let Some(buf) = buf.get_mut(..pending) else { return Ok(0) };
        match rustix::io::read(&self.master, buf) {
            Ok(n) => {
                if n > 0 {
                    self.last_input_ns.set(monotonic_ns());
                }
                Ok(n)
            }
            Err(Errno::AGAIN | Errno::IO) => Ok(0),
            Err(e) => Err(e.into()),
        }
    }

    /// Discards everything buffered in both directions (used when the reader went away, so
    /// the next one does not get stale data).
    pub fn discard_buffered(&self) {
        // A failed flush leaves stale bytes for the next reader, which copes with them.
        if let Err(e) = tcflush(&self.master, QueueSelector::IOFlush) {
            tracing::debug!("cannot flush a pty: {e}");
        }
    }
}

/// Fails if `path` exists and is not a symlink.
pub fn check_replaceable(path: &Path) -> Result<(), PtyError> {
    match std::fs::symlink_metadata(path) {
        Ok(meta) if !meta.file_type().is_symlink() => Err(PtyError::NotASymlink { path: path.to_owned() }),
        _ => Ok(()),
    }
}

/// Points `path` at `target` atomically (temporary link renamed over `path`).
pub fn point_symlink(path: &Path, target: &Path) -> Result<(), PtyError> {
    check_replaceable(path)?;
    let err = |source| PtyError::Link { path: path.to_owned(), target: target.to_owned(), source };
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "port".to_owned());
    let tmp = path.with_file_name(format!(".{name}.tb3-sim-{}.tmp", std::process::id()));
    // A leftover from an earlier attempt; if it cannot go, creating the link reports it.
    remove_if_present(&tmp);
    std::os::unix::fs::symlink(target, &tmp).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        remove_if_present(&tmp);
        err(e)
    })
}

/// Removes `path`; a missing file is fine, another failure is logged (best effort: the
/// callers report what matters).
fn remove_if_present(path: &Path) {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => tracing::debug!("cannot remove {}: {e}", path.display()),
        _ => {}
    }
}

/// Removes `path` if it is a symlink (never a regular file).
pub fn remove_symlink(path: &Path) {
    if std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        remove_if_present(path);
    }
}

/// A port: its symlink and, while "plugged in", the pty behind it.
#[derive(Debug)]
pub struct PortLink {
    path: PathBuf,
    pty: Option<Pty>,
    /// Whether a reader had the slave open at the last [`Self::poll_reader`].
    reader: bool,
}

impl PortLink {
    /// Creates the pty and the symlink at `path`.
    pub fn create(path: &Path) -> Result<Self, PtyError> {
        check_replaceable(path)?;
        let pty = Pty::open(path)?;
        point_symlink(path, pty.slave_path())?;
        Ok(Self { path: path.to_owned(), pty: Some(pty), reader: false })
    }

    /// The symlink's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The pty, unless unplugged.
    pub fn pty(&self) -> Option<&Pty> {
        self.pty.as_ref()
    }

    /// True if a reader was present at the last poll.
    pub fn reader(&self) -> bool {
        self.reader
    }

    /// Checks reader presence; on a disconnect, drops whatever was left buffered.
    pub fn poll_reader(&mut self) -> ReaderChange {
        let now = self.pty.as_ref().is_some_and(Pty::reader_present);
        let change = match (self.reader, now) {
            (false, true) => ReaderChange::Connected,
            (true, false) => {
                if let Some(pty) = &self.pty {
                    pty.discard_buffered();
                }
                ReaderChange::Disconnected
            }
            _ => ReaderChange::None,
        };
        self.reader = now;
        change
    }

    /// "Unplug": closes the master (readers get EIO/hang-up) and removes the symlink.
    pub fn unplug(&mut self) {
        self.pty = None;
        self.reader = false;
        remove_symlink(&self.path);
    }

    /// "Replug": a new pty behind the same path.
    pub fn replug(&mut self) -> Result<(), PtyError> {
        let pty = Pty::open(&self.path)?;
        point_symlink(&self.path, pty.slave_path())?;
        self.pty = Some(pty);
        self.reader = false;
        Ok(())
    }

    /// True unless unplugged.
    pub fn plugged(&self) -> bool {
        self.pty.is_some()
    }
}

impl Drop for PortLink {
    fn drop(&mut self) {
        remove_symlink(&self.path);
    }
}
