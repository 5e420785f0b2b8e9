//! Ports: pty behind a symlink, reader detection, unplug/replug, and never replacing a file.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use std::path::Path;
use std::time::Duration;

use lightseek_tb3_sim::outbox::Outbox;
use lightseek_tb3_sim::pty::{PortLink, PtyError, ReaderChange, check_replaceable, point_symlink};
use lightseek_testkit::pty::Terminal;
use lightseek_testkit::temp_dir;

fn open_reader(path: &Path) -> Terminal {
    Terminal::open(path)
}

#[test]
fn a_reader_sees_what_is_written_and_its_presence_is_tracked() {
    let dir = temp_dir("tb3-sim-pty");
    let path = dir.path().join("port");
    let mut link = PortLink::create(&path).expect("created");
    let target = std::fs::read_link(&path).expect("symlink");
    assert!(target.starts_with("/dev/pts/"), "{target:?}");
    assert_eq!(link.poll_reader(), ReaderChange::None);
    assert!(!link.reader());

    let mut reader = open_reader(&path);
    assert_eq!(link.poll_reader(), ReaderChange::Connected);
    let mut outbox = Outbox::new(64);
    assert!(outbox.push(b"$LUX\r\n"));
    assert!(!outbox.push(&[0u8; 64]), "a unit that does not fit is refused whole");
    let pty = link.pty().expect("plugged");
    assert_eq!(outbox.flush(pty).expect("written"), 6);
    assert!(outbox.is_empty());
    let got = reader.read_until(Duration::from_millis(200), |b| b.len() >= 6);
    assert_eq!(got, b"$LUX\r\n", "raw: no CR/LF translation");

    drop(reader);
    assert_eq!(link.poll_reader(), ReaderChange::Disconnected);

    link.unplug();
    assert!(std::fs::symlink_metadata(&path).is_err(), "unplugged: symlink gone");
    assert!(link.pty().is_none());
    link.replug().expect("replugged");
    let new_target = std::fs::read_link(&path).expect("symlink back");
    assert!(new_target.starts_with("/dev/pts/"));
    let _reader = open_reader(&path);
    assert_eq!(link.poll_reader(), ReaderChange::Connected);
    drop(link);
    assert!(std::fs::symlink_metadata(&path).is_err(), "dropped: symlink removed");
}

#[test]
fn stale_symlinks_are_replaced_regular_files_never() {
    let dir = temp_dir("tb3-sim-pty");
    let link_path = dir.path().join("stale");
    std::os::unix::fs::symlink("/nonexistent", &link_path).expect("symlink");
    let link = PortLink::create(&link_path).expect("replaces a stale symlink");
    assert!(std::fs::read_link(&link_path).expect("link").starts_with("/dev/pts/"));
    drop(link);

    let file = dir.path().join("file");
    std::fs::write(&file, b"keep").expect("file");
    assert!(matches!(check_replaceable(&file), Err(PtyError::NotASymlink { .. })));
    assert!(matches!(PortLink::create(&file), Err(PtyError::NotASymlink { .. })));
    assert!(matches!(point_symlink(&file, Path::new("/dev/null")), Err(PtyError::NotASymlink { .. })));
    let e = PortLink::create(&file).expect_err("refused").to_string();
    assert!(e.contains(&file.display().to_string()), "{e}");
    assert_eq!(std::fs::read(&file).expect("kept"), b"keep");
}
