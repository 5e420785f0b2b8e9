//! The serial side: opening the port (and saying why it failed) and sorting read results
//! into data, nothing-yet, and link-lost.

use std::io;
use std::os::fd::{AsRawFd, BorrowedFd};
use std::time::Duration;

use lightseek_device::LightPort;
use lightseek_runtime::tty::{Input, InputWait};
use serialport::{ErrorKind, TTYPort};

/// Why the port could not be opened; every variant names the port.
#[derive(Debug, thiserror::Error)]
pub enum OpenPortError {
    /// No such device (unplugged, wrong path, dangling udev symlink).
    #[error("serial port {port} not found")]
    Missing {
        /// Port path.
        port: String,
    },
    /// Another process holds the port (TIOCEXCL or flock).
    #[error("serial port {port} is busy: {detail}")]
    Busy {
        /// Port path.
        port: String,
        /// OS detail.
        detail: String,
    },
    /// Anything else: permissions, not a tty, settings refused.
    #[error("cannot open serial port {port}: {detail}")]
    Failed {
        /// Port path.
        port: String,
        /// OS detail.
        detail: String,
    },
}

impl OpenPortError {
    /// Sorts a serialport error for `port`.
    pub fn classify(port: &str, error: &serialport::Error) -> Self {
        let port = port.to_owned();
        let detail = error.description.clone();
        match error.kind() {
            ErrorKind::Io(io::ErrorKind::NotFound) => Self::Missing { port },
            ErrorKind::NoDevice => Self::Busy { port, detail },
            _ => Self::Failed { port, detail },
        }
    }
}

/// Something that can (re)open the device; the driver's reconnect logic only needs this,
/// so tests and the deterministic harness can swap the serial port for a fake.
pub trait Opener {
    /// The opened device. Its `read` must not wait: `WouldBlock` (or `TimedOut`) when no
    /// byte is there; the host waits for input between polls instead.
    type Port: io::Read;
    /// One open attempt.
    fn open(&mut self) -> Result<Self::Port, OpenPortError>;
    /// The device path, for logs.
    fn port_name(&self) -> &str;
}

/// An [`Opener`] and the port it opened, if any: the [`LightPort`] of a
/// [`crate::ports::DriverPorts`] implementation.
pub struct Link<O: Opener> {
    opener: O,
    port: Option<O::Port>,
}

impl<O: Opener + std::fmt::Debug> std::fmt::Debug for Link<O> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Link").field("opener", &self.opener).field("open", &self.port.is_some()).finish()
    }
}

impl<O: Opener> Link<O> {
    /// Nothing open yet.
    pub fn new(opener: O) -> Self {
        Self { opener, port: None }
    }

    /// The open port, for the host's wait on its input.
    pub fn port_mut(&mut self) -> Option<&mut O::Port> {
        self.port.as_mut()
    }
}

/// The driver's view of the port.
impl<O: Opener> LightPort for Link<O> {
    type OpenError = OpenPortError;

    /// One open attempt; on success it replaces any port still held.
    fn open_port(&mut self) -> Result<(), OpenPortError> {
        self.port = Some(self.opener.open()?);
        Ok(())
    }

    /// Reads from the open port; `NotConnected` when none is.
    fn read_port(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.port.as_mut() {
            Some(port) => io::Read::read(port, buf),
            None => Err(io::ErrorKind::NotConnected.into()),
        }
    }

    /// Drops the port.
    fn close_port(&mut self) {
        self.port = None;
    }

    /// The device path, for logs.
    fn port_name(&self) -> &str {
        self.opener.port_name()
    }
}

/// Opens a real serial port: 8N1, no flow control, exclusive, with a read timeout.
#[derive(Debug, Clone)]
pub struct SerialOpener {
    path: String,
    baud: u32,
    read_timeout: Duration,
}

impl SerialOpener {
    /// Opener for `path` at `baud`. `read_timeout_ms` is the tty's own read timeout, a
    /// backstop only: the driver reads once input is there ([`SerialPort::wait_input`]).
    pub fn new(path: &str, baud: u32, read_timeout_ms: u64) -> Self {
        Self { path: path.to_owned(), baud, read_timeout: Duration::from_millis(read_timeout_ms) }
    }
}

impl Opener for SerialOpener {
    type Port = SerialPort;

    fn open(&mut self) -> Result<SerialPort, OpenPortError> {
        let port = serialport::new(self.path.as_str(), self.baud)
            .timeout(self.read_timeout)
            .exclusive(true)
            .open_native()
            .map_err(|e| OpenPortError::classify(&self.path, &e))?;
        let input = InputWait::new(port_fd(&port))
            .map_err(|e| OpenPortError::Failed { port: self.path.clone(), detail: format!("epoll: {e}") })?;
        Ok(SerialPort { port, input, wait_error: None })
    }

    fn port_name(&self) -> &str {
        &self.path
    }
}

/// `port`'s descriptor, borrowed for as long as `port` is: serialport 4 offers `AsRawFd` but
/// not `AsFd`, so this is the one place the borrow is asserted by hand.
fn port_fd(port: &TTYPort) -> BorrowedFd<'_> {
    // SAFETY: a `TTYPort` owns its open descriptor and closes it only on drop, which the
    // returned borrow (tied to `port`'s lifetime) cannot outlive.
    unsafe { BorrowedFd::borrow_raw(port.as_raw_fd()) }
}

/// An open serial port whose waits for input avoid the tty layer's unbounded wait for its
/// kernel worker ([`lightseek_runtime::tty`]): on a starved machine a wait returns on time,
/// so the loop keeps sending health and its watchdog keep-alive. Its reads never wait.
#[derive(Debug)]
pub struct SerialPort {
    port: TTYPort,
    input: InputWait,
    /// A failed wait, reported by the next read (which then drops the link, as a read
    /// error does).
    wait_error: Option<io::Error>,
}

impl SerialPort {
    /// Waits at most `timeout` for input (or a hang-up). The host calls this between polls;
    /// an error is kept for the next read.
    pub fn wait_input(&mut self, timeout: Duration) {
        if let Err(e) = self.input.wait(timeout) {
            self.wait_error = Some(e);
        }
    }
}

impl io::Read for SerialPort {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if let Some(e) = self.wait_error.take() {
            return Err(e);
        }
        match self.input.wait(Duration::ZERO)? {
            Input::TimedOut => Err(io::ErrorKind::WouldBlock.into()),
            // Input is there (the read does not wait), or the read reports the hang-up.
            Input::Ready | Input::Closed => self.port.read(buf),
        }
    }
}

/// What one read returned, sorted.
#[derive(Debug)]
pub enum ReadOutcome {
    /// `n` bytes arrived.
    Data(usize),
    /// Nothing within the timeout (or the read was interrupted by a signal).
    Idle,
    /// The device is gone or broken: close it and reconnect.
    Lost(LinkLost),
}

/// Why the link was dropped.
#[derive(Debug, thiserror::Error)]
pub enum LinkLost {
    /// The read returned end of file.
    #[error("end of file")]
    Eof,
    /// The read failed (EIO, hang-up, device removed).
    #[error("read error: {0}")]
    Read(#[source] io::Error),
}

/// Timeouts, `WouldBlock` and `EINTR` are normal idling; `Ok(0)` and any other error mean
/// the device went away.
pub fn classify_read(result: io::Result<usize>) -> ReadOutcome {
    match result {
        Ok(0) => ReadOutcome::Lost(LinkLost::Eof),
        Ok(n) => ReadOutcome::Data(n),
        Err(e) => match e.kind() {
            io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted => ReadOutcome::Idle,
            _ => ReadOutcome::Lost(LinkLost::Read(e)),
        },
    }
}
