//! A cross-process lock for tests that must not overlap (real-time loops sharing two cores)
//! even when the harness runs several test binaries, or threads of one, at once.

use std::fs::File;
use std::os::fd::AsRawFd;

use crate::or_panic::OrPanic;

/// Holds the lock until dropped.
#[derive(Debug)]
pub struct ExclusiveLock {
    _file: File,
}

/// Blocks until this process holds the lock `name` (a file in the temp dir) exclusively.
#[track_caller]
pub fn exclusive(name: &str) -> ExclusiveLock {
    let path = std::env::temp_dir().join(format!("{name}.lock"));
    let file = File::options()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .or_panic(&format!("open {}", path.display()));
    // SAFETY: flock(2) on a descriptor we own; the lock goes with the descriptor.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) };
    assert_eq!(rc, 0, "flock {}: {}", path.display(), std::io::Error::last_os_error());
    ExclusiveLock { _file: file }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_holder_waits_for_the_first() {
        let name = format!("lightseek-testkit-lock-{}", std::process::id());
        let first = exclusive(&name);
        let (tx, rx) = std::sync::mpsc::channel();
        let waiter = std::thread::spawn(move || {
            let _second = exclusive(&name);
            tx.send(()).unwrap();
        });
        assert!(rx.recv_timeout(std::time::Duration::from_millis(100)).is_err(), "got the lock while held");
        drop(first);
        assert!(rx.recv_timeout(std::time::Duration::from_secs(10)).is_ok(), "never got the lock");
        drop(waiter.join());
    }
}
