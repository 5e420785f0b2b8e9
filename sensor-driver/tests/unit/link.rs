use std::io::{self, Read};
use std::time::Duration;

use lightseek_device::LightPort;
use lightseek_sensor_driver::link::{Link, LinkLost, OpenPortError, Opener, ReadOutcome, SerialOpener, classify_read};
use lightseek_testkit::pty::Pty;

#[test]
fn timeouts_and_interrupts_are_idle() {
    for kind in [io::ErrorKind::TimedOut, io::ErrorKind::WouldBlock, io::ErrorKind::Interrupted] {
        assert!(matches!(classify_read(Err(io::Error::from(kind))), ReadOutcome::Idle), "{kind:?}");
    }
}

#[test]
fn data_eof_and_errors_are_sorted() {
    assert!(matches!(classify_read(Ok(17)), ReadOutcome::Data(17)));
    assert!(matches!(classify_read(Ok(0)), ReadOutcome::Lost(LinkLost::Eof)));
    for kind in [io::ErrorKind::BrokenPipe, io::ErrorKind::Other, io::ErrorKind::NotFound] {
        assert!(matches!(classify_read(Err(io::Error::from(kind))), ReadOutcome::Lost(LinkLost::Read(_))), "{kind:?}");
    }
}

#[test]
fn open_errors_are_classified_and_name_the_port() {
    let missing = serialport::Error::new(serialport::ErrorKind::Io(io::ErrorKind::NotFound), "No such file");
    let busy = serialport::Error::new(serialport::ErrorKind::NoDevice, "Unable to acquire exclusive lock");
    let other = serialport::Error::new(serialport::ErrorKind::Unknown, "Input/output error");
    let m = OpenPortError::classify("/dev/x", &missing);
    let b = OpenPortError::classify("/dev/x", &busy);
    let o = OpenPortError::classify("/dev/x", &other);
    assert!(matches!(m, OpenPortError::Missing { .. }));
    assert!(matches!(b, OpenPortError::Busy { .. }));
    assert!(matches!(o, OpenPortError::Failed { .. }));
    for e in [m, b, o] {
        assert!(e.to_string().contains("/dev/x"), "{e}");
    }
}

#[test]
fn opening_a_missing_path_is_missing() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let path = dir.path().join("no-such-port");
    let path = path.to_string_lossy().into_owned();
    let mut opener = SerialOpener::new(&path, 115_200, 20);
    assert_eq!(opener.port_name(), path);
    match opener.open() {
        Err(OpenPortError::Missing { port }) => assert_eq!(port, path),
        Err(e) => panic!("wrong kind: {e}"),
        Ok(_) => panic!("opened a missing port"),
    }
}

/// An in-memory device, as the harness gives one: each open hands out the bytes queued.
struct MemOpener {
    bytes: Vec<u8>,
}

impl Opener for MemOpener {
    type Port = io::Cursor<Vec<u8>>;

    fn open(&mut self) -> Result<Self::Port, OpenPortError> {
        Ok(io::Cursor::new(std::mem::take(&mut self.bytes)))
    }

    fn port_name(&self) -> &str {
        "mem"
    }
}

#[test]
fn a_link_reads_only_while_its_port_is_open() {
    let mut link = Link::new(MemOpener { bytes: b"abc".to_vec() });
    let mut buf = [0u8; 8];
    assert_eq!(link.read_port(&mut buf).map_err(|e| e.kind()), Err(io::ErrorKind::NotConnected));
    assert!(link.port_mut().is_none());
    link.open_port().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(link.read_port(&mut buf).ok(), Some(3));
    assert_eq!(&buf[..3], b"abc");
    link.close_port();
    assert!(link.port_mut().is_none());
    assert_eq!(link.port_name(), "mem");
}

#[test]
fn a_serial_port_read_never_waits_and_its_wait_ends_on_input() {
    let mut pty = Pty::open();
    pty.close_slave();
    let path = pty.slave_path().to_string_lossy().into_owned();
    // A 1 s tty timeout: a read that waited would come back TimedOut, not WouldBlock.
    let mut port = SerialOpener::new(&path, 115_200, 1_000).open().unwrap_or_else(|e| panic!("{e}"));
    let mut buf = [0u8; 16];
    assert_eq!(port.read(&mut buf).map_err(|e| e.kind()), Err(io::ErrorKind::WouldBlock));
    pty.write(b"$LUX");
    port.wait_input(Duration::from_secs(5));
    assert_eq!(port.read(&mut buf).ok(), Some(4));
    assert_eq!(&buf[..4], b"$LUX");
}
