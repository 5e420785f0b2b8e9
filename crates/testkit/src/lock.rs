//! A cross-process lock for tests that must not overlap (real-time loops sharing two cores)
//! even when the harness runs several test binaries, or threads of one, at once.

use std::fs::File;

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
    // flock(2) on Linux; the lock goes with the descriptor.
    file.lock().or_panic(&format!("flock {}", path.display()));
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
