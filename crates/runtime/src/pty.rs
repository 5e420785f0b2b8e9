//! Pseudo-terminal pairs, for processes that stand in for serial devices (tb3-sim's fake
//! boards) and for tests of the tty code.

use std::ffi::OsString;
use std::io;
use std::os::fd::{AsRawFd, BorrowedFd, OwnedFd};
use std::os::unix::ffi::OsStringExt;
use std::path::PathBuf;

use rustix::fs::{Mode, OFlags, open};
use rustix::io::Errno;
use rustix::pty::{OpenptFlags, grantpt, ioctl_tiocgptpeer, openpt, ptsname, unlockpt};
use rustix::termios::{OptionalActions, tcgetattr, tcsetattr};

/// Both ends of a new pseudo-terminal, close-on-exec and neither the controlling terminal:
/// a child process never inherits the device's end.
#[derive(Debug)]
pub struct PtyPair {
    /// The device's end.
    pub master: OwnedFd,
    /// The end a serial client opens, already open once here.
    pub slave: OwnedFd,
    /// The slave's device path, e.g. `/dev/pts/7`.
    pub slave_path: PathBuf,
}

/// Opens a pair with the kernel's default line settings (canonical, echo): callers set raw
/// mode on the master if the pair carries bytes rather than lines.
///
/// # Errors
/// The kernel refused a step (no free pty, `/dev/ptmx` missing).
pub fn open_pty() -> io::Result<PtyPair> {
    let flags = OpenptFlags::RDWR | OpenptFlags::NOCTTY | OpenptFlags::CLOEXEC;
    let master = openpt(flags)?;
    grantpt(&master)?;
    unlockpt(&master)?;
    let slave_path = PathBuf::from(OsString::from_vec(ptsname(&master, Vec::new())?.into_bytes()));
    // The peer by its master (TIOCGPTPEER), not by path: no other process can slip in between.
    // Kernels before 4.13 and qemu-user (the aarch64 loopback in CI) lack that ioctl: there the
    // slave is opened by the path the kernel just named.
    let slave = match ioctl_tiocgptpeer(&master, flags) {
        Ok(fd) => fd,
        Err(e) if [Errno::NOSYS, Errno::NOTTY, Errno::INVAL].contains(&e) => {
            open(&slave_path, OFlags::RDWR | OFlags::NOCTTY | OFlags::CLOEXEC, Mode::empty())?
        }
        Err(e) => return Err(e.into()),
    };
    Ok(PtyPair { master, slave, slave_path })
}

/// Puts the tty of `fd` in raw mode (bytes as sent: no echo, no line editing, no CR/LF
/// mapping), as a pair that carries a device's bytes needs.
///
/// # Errors
/// `fd` is not a tty, or the kernel refused the settings.
pub fn set_raw(fd: BorrowedFd<'_>) -> io::Result<()> {
    match tcgetattr(fd) {
        Ok(mut termios) => {
            termios.make_raw();
            tcsetattr(fd, OptionalActions::Now, &termios)?;
            Ok(())
        }
        // rustix asks with TCGETS2, which qemu-user (the aarch64 loopback in CI) lacks; the C
        // library's calls use the older TCGETS/TCSETS that every kernel and emulator has.
        Err(Errno::NOSYS) => set_raw_by_libc(fd),
        Err(e) => Err(e.into()),
    }
}

fn set_raw_by_libc(fd: BorrowedFd<'_>) -> io::Result<()> {
    let mut termios = std::mem::MaybeUninit::<libc::termios>::uninit();
    // SAFETY: `fd` is a descriptor borrowed for this call; tcgetattr fills the whole struct
    // before assume_init reads it (checked by its return value); cfmakeraw and tcsetattr only
    // read and write that struct.
    unsafe {
        if libc::tcgetattr(fd.as_raw_fd(), termios.as_mut_ptr()) != 0 {
            return Err(io::Error::last_os_error());
        }
        let mut termios = termios.assume_init();
        libc::cfmakeraw(&mut termios);
        if libc::tcsetattr(fd.as_raw_fd(), libc::TCSANOW, &termios) != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::fd::AsFd;

    #[test]
    fn the_pair_is_connected_and_named_by_its_slave() {
        let pair = open_pty().unwrap();
        let linked = std::fs::read_link(format!("/proc/self/fd/{}", pair.slave.as_raw_fd())).unwrap();
        assert_eq!(linked, pair.slave_path);
        assert!(pair.slave_path.starts_with("/dev/pts"));
        assert_eq!(rustix::io::write(&pair.master, b"hi\n").unwrap(), 3);
        let mut buf = [0u8; 8];
        assert_eq!(rustix::io::read(&pair.slave, &mut buf).unwrap(), 3);
        assert_eq!(&buf[..3], b"hi\n");
    }

    #[test]
    fn raw_mode_passes_bytes_as_sent_both_ways_it_can_be_set() {
        let pair = open_pty().unwrap();
        set_raw(pair.master.as_fd()).unwrap();
        assert_eq!(rustix::io::write(&pair.master, b"a\r\x03").unwrap(), 3);
        let mut buf = [0u8; 8];
        assert_eq!(rustix::io::read(&pair.slave, &mut buf).unwrap(), 3);
        assert_eq!(&buf[..3], b"a\r\x03");
        // The fallback path alone, as qemu-user takes it.
        let pair = open_pty().unwrap();
        set_raw_by_libc(pair.master.as_fd()).unwrap();
        assert!(!tcgetattr(&pair.master).unwrap().local_modes.contains(rustix::termios::LocalModes::ECHO));
    }

    #[test]
    fn both_ends_are_close_on_exec() {
        let pair = open_pty().unwrap();
        for fd in [&pair.master, &pair.slave] {
            assert!(rustix::io::fcntl_getfd(fd).unwrap().contains(rustix::io::FdFlags::CLOEXEC));
        }
    }
}
