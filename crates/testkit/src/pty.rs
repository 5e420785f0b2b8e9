//! Pseudo-terminals standing in for serial devices: a [`Pty`] pair (the test holds the
//! device's end, the process under test opens the other by path), a [`PortLink`] symlink
//! so a device can be "unplugged" and "replugged" under one path, and [`Terminal`] reads
//! with timeouts on either end.
//!
//! ```
//! use std::time::Duration;
//! use lightseek_testkit::pty::{PortLink, Pty, Terminal};
//!
//! let mut board = Pty::open();
//! let link = PortLink::new("lightsensor");
//! link.point_to(&board);
//! let mut host = Terminal::open(&link.path());
//! board.write(b"$LUX,1\r\n");
//! assert_eq!(host.read_until(Duration::from_secs(5), |b| b.ends_with(b"\n")), b"$LUX,1\r\n");
//! ```

use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::Duration;

use lightseek_runtime::pty::{PtyPair, open_pty, set_raw};
use rustix::event::{PollFd, PollFlags, poll};
use rustix::fs::{Mode, OFlags};
use rustix::io::Errno;
use rustix::time::Timespec;

use crate::or_panic::OrPanic;
use crate::wait::Deadline;

/// CLOCK_MONOTONIC in nanoseconds: the clock of the bus timestamps, so bytes read here
/// compare with samples' stamps.
pub use lightseek_runtime::monotonic_ns;

/// One end of a terminal, with reads bounded in time.
#[derive(Debug)]
pub struct Terminal {
    file: File,
}

impl Terminal {
    /// Opens a terminal device by path (a pty slave a process under test created, e.g. the
    /// simulator's light port), in raw mode, not as the controlling terminal.
    #[track_caller]
    pub fn open(path: &Path) -> Self {
        let fd = rustix::fs::open(path, OFlags::RDWR | OFlags::NOCTTY | OFlags::CLOEXEC, Mode::empty())
            .or_panic(&format!("open {}", path.display()));
        set_raw(fd.as_fd()).or_panic(&format!("raw mode on {}", path.display()));
        Self { file: File::from(fd) }
    }

    /// The open file (for `flock`, `fstat`, or a direct read).
    pub fn file(&self) -> &File {
        &self.file
    }

    /// Writes all of `bytes`.
    #[track_caller]
    pub fn write(&mut self, bytes: &[u8]) {
        self.file.write_all(bytes).or_panic("write to the terminal");
    }

    /// Waits at most `timeout` for bytes and reads what is there: `Ok(0)` on a timeout.
    /// An error is the other end's state: EIO while nobody holds a pty's slave open.
    pub fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> std::io::Result<usize> {
        let timeout = Timespec::try_from(timeout).unwrap_or(Timespec { tv_sec: i64::MAX, tv_nsec: 0 });
        let mut fds = [PollFd::new(&self.file, PollFlags::IN)];
        match poll(&mut fds, Some(&timeout)) {
            Ok(0) | Err(Errno::INTR) => Ok(0),
            Ok(_) => self.file.read(buf),
            Err(e) => Err(e.into()),
        }
    }

    /// Everything that arrives within `duration`, in chunks stamped with [`monotonic_ns`]
    /// when read. Read errors (a hung-up other end) end nothing early: they count as silence.
    pub fn read_chunks_for(&mut self, duration: Duration) -> Vec<(u64, Vec<u8>)> {
        let deadline = Deadline::after(duration);
        let mut chunks = Vec::new();
        let mut buf = [0u8; 4096];
        while !deadline.passed() {
            match self.read_timeout(&mut buf, deadline.remaining().min(Duration::from_millis(50))) {
                Ok(n) if n > 0 => chunks.push((monotonic_ns(), buf[..n].to_vec())),
                Ok(_) => {}
                Err(_) => std::thread::sleep(Duration::from_millis(5).min(deadline.remaining())),
            }
        }
        chunks
    }

    /// Everything that arrives within `duration`, as one byte string.
    pub fn read_for(&mut self, duration: Duration) -> Vec<u8> {
        self.read_chunks_for(duration).into_iter().flat_map(|(_, c)| c).collect()
    }

    /// Reads until `done(bytes so far)` holds or `timeout` passes; returns the bytes read
    /// (check `done` again to tell a timeout).
    pub fn read_until(&mut self, timeout: Duration, mut done: impl FnMut(&[u8]) -> bool) -> Vec<u8> {
        let deadline = Deadline::after(timeout);
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        while !done(&got) && !deadline.passed() {
            match self.read_timeout(&mut buf, deadline.remaining().min(Duration::from_millis(50))) {
                Ok(n) => got.extend_from_slice(&buf[..n]),
                Err(_) => std::thread::sleep(Duration::from_millis(5).min(deadline.remaining())),
            }
        }
        got
    }
}

/// A pseudo-terminal pair in raw mode. The master is the device (the test reads and writes
/// it as the board would); the slave, at [`Pty::slave_path`], is what the process under test
/// opens. Both descriptors are close-on-exec, so a child never holds the master: dropping
/// the `Pty` hangs up the child's end, as unplugging a USB device does.
#[derive(Debug)]
pub struct Pty {
    master: Terminal,
    slave: Option<OwnedFd>,
    slave_path: PathBuf,
}

impl Pty {
    /// A fresh pair; the test keeps the slave open too until [`Pty::close_slave`].
    #[track_caller]
    pub fn open() -> Self {
        let PtyPair { master, slave, slave_path } = open_pty().or_panic("open a pty pair");
        // On Linux, termios calls on the master act on the pair's line settings.
        set_raw(master.as_fd()).or_panic("raw mode on the pty");
        Self { master: Terminal { file: File::from(master) }, slave: Some(slave), slave_path }
    }

    /// The slave device, e.g. `/dev/pts/7`.
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }

    /// The slave descriptor the test holds (e.g. to `flock` it: a busy port), `None` after
    /// [`Pty::close_slave`].
    pub fn slave_fd(&self) -> Option<BorrowedFd<'_>> {
        self.slave.as_ref().map(AsFd::as_fd)
    }

    /// Closes the test's slave descriptor, so the process under test is the slave's only
    /// user (its exclusive lock and its reopen after a hang-up then behave as on a real
    /// port). Until it opens the slave, reads on the master fail with EIO.
    pub fn close_slave(&mut self) {
        self.slave = None;
    }

    /// The device's end.
    pub fn master(&mut self) -> &mut Terminal {
        &mut self.master
    }

    /// Sends bytes as the device would.
    #[track_caller]
    pub fn write(&mut self, bytes: &[u8]) {
        self.master.write(bytes);
    }
}

/// A port path in a fresh temp dir, a symlink that can point at one pty after another (a
/// device unplugged and replugged under the same name, as udev's `/dev/ttyACM-*` links).
/// The temp dir, with its symlink, goes when this is dropped.
#[derive(Debug)]
pub struct PortLink {
    dir: tempfile::TempDir,
    name: String,
}

impl PortLink {
    /// A link named `name` (not created until [`PortLink::point_to`]).
    #[track_caller]
    pub fn new(name: &str) -> Self {
        Self { dir: tempfile::tempdir().or_panic("temp dir for a port link"), name: name.to_owned() }
    }

    /// The path to give the process under test.
    pub fn path(&self) -> PathBuf {
        self.dir.path().join(&self.name)
    }

    /// The temp dir (for config files, logs and sockets next to the port).
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// Points the link at `pty`'s slave, atomically replacing an old target.
    #[track_caller]
    pub fn point_to(&self, pty: &Pty) {
        let tmp = self.dir.path().join(format!("{}.new", self.name));
        if tmp.symlink_metadata().is_ok() {
            std::fs::remove_file(&tmp).or_panic("remove a stale link");
        }
        std::os::unix::fs::symlink(pty.slave_path(), &tmp).or_panic("symlink to the pty");
        std::fs::rename(&tmp, self.path()).or_panic("rename the port link");
    }

    /// Removes the link (the port path disappears, as a device's on unplug); a missing
    /// link is no error.
    #[track_caller]
    pub fn remove(&self) {
        if self.path().symlink_metadata().is_ok() {
            std::fs::remove_file(self.path()).or_panic("remove the port link");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_cross_the_pair_untouched_both_ways() {
        let mut pty = Pty::open();
        let mut slave = Terminal::open(pty.slave_path());
        let bytes = [b'a', b'\r', b'\n', 0x00, 0xff, 0x03, 0x11];
        pty.write(&bytes);
        assert_eq!(slave.read_until(Duration::from_secs(5), |b| b.len() >= bytes.len()), bytes);
        slave.write(b"back\n");
        assert_eq!(pty.master().read_until(Duration::from_secs(5), |b| b.ends_with(b"\n")), b"back\n");
    }

    #[test]
    fn reads_time_out_without_data() {
        let mut pty = Pty::open();
        let mut buf = [0u8; 8];
        let start = std::time::Instant::now();
        assert_eq!(crate::ok(pty.master().read_timeout(&mut buf, Duration::from_millis(30))), 0);
        assert!(start.elapsed() >= Duration::from_millis(25));
        assert!(pty.master().read_for(Duration::from_millis(30)).is_empty());
    }

    #[test]
    fn chunks_are_stamped_on_the_monotonic_clock() {
        let mut pty = Pty::open();
        let mut slave = Terminal::open(pty.slave_path());
        let before = monotonic_ns();
        pty.write(b"x");
        let chunks = slave.read_chunks_for(Duration::from_millis(50));
        assert_eq!(chunks.iter().flat_map(|(_, c)| c.clone()).collect::<Vec<_>>(), b"x");
        assert!(chunks.iter().all(|(t, _)| *t >= before && *t <= monotonic_ns()));
    }

    #[test]
    fn a_link_follows_a_replug_and_can_be_removed() {
        let link = PortLink::new("dev");
        let first = Pty::open();
        link.point_to(&first);
        assert_eq!(crate::ok(std::fs::read_link(link.path())), first.slave_path());
        let second = Pty::open();
        link.point_to(&second);
        assert_eq!(crate::ok(std::fs::read_link(link.path())), second.slave_path());
        link.remove();
        assert!(!link.path().exists());
        link.remove();
        assert!(first.slave_fd().is_some());
    }

    #[test]
    fn closing_the_slave_leaves_the_master_reading_eio_until_reopened() {
        let mut pty = Pty::open();
        pty.close_slave();
        assert!(pty.slave_fd().is_none());
        let mut buf = [0u8; 4];
        assert!(pty.master().read_timeout(&mut buf, Duration::from_millis(20)).is_err());
        let mut slave = Terminal::open(pty.slave_path());
        slave.write(b"ok");
        assert_eq!(pty.master().read_until(Duration::from_secs(5), |b| b.len() >= 2), b"ok");
    }
}
