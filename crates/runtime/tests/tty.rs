//! InputWait on a pty: times out on time, returns as soon as input is there, reports the far
//! end's close, and counts what is pending without reading it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use lightseek_runtime::pty::open_pty;
use lightseek_runtime::tty::{Input, InputWait, write_all};

#[test]
fn waits_its_timeout_returns_on_input_and_reports_the_close() {
    let pair = open_pty().unwrap();
    let (master, slave) = (pair.master, pair.slave);
    let wait = InputWait::new(slave.as_fd()).unwrap();
    let t = Instant::now();
    assert_eq!(wait.wait(Duration::from_millis(30)).unwrap(), Input::TimedOut);
    assert!(t.elapsed() >= Duration::from_millis(30), "{:?}", t.elapsed());
    assert_eq!(wait.wait(Duration::ZERO).unwrap(), Input::TimedOut);

    // A line (the pty starts canonical: TIOCINQ counts complete lines).
    write_all(&master, b"$LUX,1\n", Duration::from_secs(1)).unwrap();
    assert_eq!(wait.wait(Duration::from_secs(10)).unwrap(), Input::Ready);
    assert_eq!(wait.pending().unwrap(), 7);
    // Still pending until read: a second wait returns at once.
    let t = Instant::now();
    assert_eq!(wait.wait(Duration::from_secs(10)).unwrap(), Input::Ready);
    assert!(t.elapsed() < Duration::from_secs(5));
    let mut buf = [0u8; 16];
    assert_eq!(rustix::io::read(&slave, &mut buf).unwrap(), 7);
    assert_eq!(wait.pending().unwrap(), 0);

    drop(master);
    assert_eq!(wait.wait(Duration::from_secs(10)).unwrap(), Input::Closed);
}
