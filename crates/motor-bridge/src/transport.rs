//! The byte pipe under the protocol: a serial port in the binary, an in-memory device in
//! unit tests and the deterministic harness. The transport is also the link's clock (reply
//! deadlines, write times), so a virtual transport brings virtual time with it.

use std::io::{self, Read};
use std::os::fd::{AsRawFd, BorrowedFd};
use std::path::Path;
use std::time::Duration;

use lightseek_runtime::tty::{self, Input, InputWait};
use serialport::SerialPort;

/// A bidirectional byte stream with read timeouts, and the clock those timeouts run on.
pub trait Transport {
    /// The time on the transport's clock (CLOCK_MONOTONIC ns for a serial port; virtual time
    /// for an in-memory one, which its `read_timeout` may advance). The link reads no other clock.
    fn now_ns(&self) -> u64;
    /// Writes every byte (blocking at most briefly).
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Reads what arrives within `timeout`; `Ok(0)` when nothing did.
    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;
    /// Drops input not read yet (late replies of an earlier transaction).
    fn discard_input(&mut self) -> io::Result<()>;
}

/// No port (closed while reconnecting): every operation fails as "not connected".
impl<T: Transport> Transport for Option<T> {
    /// 0 without a port: nothing is sent or waited for then, so no deadline needs the time.
    fn now_ns(&self) -> u64 {
        self.as_ref().map_or(0, Transport::now_ns)
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.as_mut().map_or_else(|| Err(io::ErrorKind::NotConnected.into()), |t| t.write_all(bytes))
    }

    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.as_mut().map_or_else(|| Err(io::ErrorKind::NotConnected.into()), |t| t.read_timeout(buf, timeout))
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.as_mut().map_or_else(|| Err(io::ErrorKind::NotConnected.into()), Transport::discard_input)
    }
}

/// A serial port (or pseudo-terminal) opened raw, 8N1, no flow control, exclusive. Reads
/// wait for input through [`InputWait`], never in the tty layer's unbounded wait for its
/// kernel worker, so a reply timeout holds on a starved machine and the cycle goes on.
#[derive(Debug)]
pub struct SerialTransport {
    port: serialport::TTYPort,
    input: InputWait,
}

/// Write timeout: a USB CDC or pty that takes longer than this is treated as broken.
const WRITE_TIMEOUT: Duration = Duration::from_millis(100);

impl SerialTransport {
    /// Opens `path` at `baud`.
    pub fn open(path: &Path, baud: u32) -> Result<Self, serialport::Error> {
        let port = serialport::new(path.to_string_lossy(), baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(WRITE_TIMEOUT)
            .open_native()?;
        let input = InputWait::new(port_fd(&port)).map_err(serialport::Error::from)?;
        // Non-blocking writes: `write_all` waits for room itself, without poll().
        tty::set_nonblocking(port_fd(&port)).map_err(serialport::Error::from)?;
        Ok(Self { port, input })
    }
}

/// `port`'s descriptor, borrowed for as long as `port` is: serialport 4 offers `AsRawFd` but
/// not `AsFd`, so this is the one place the borrow is asserted by hand.
fn port_fd(port: &serialport::TTYPort) -> BorrowedFd<'_> {
    // SAFETY: a `TTYPort` owns its open descriptor and closes it only on drop, which the
    // returned borrow (tied to `port`'s lifetime) cannot outlive.
    unsafe { BorrowedFd::borrow_raw(port.as_raw_fd()) }
}

impl Transport for SerialTransport {
    fn now_ns(&self) -> u64 {
        lightseek_runtime::monotonic_ns()
    }

    /// Written straight to the descriptor ([`tty::write_all`]): serialport's write polls
    /// for room first, and a tty's poll waits for the input worker when a reply is on its way.
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        tty::write_all(port_fd(&self.port), bytes, WRITE_TIMEOUT)
    }

    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if self.input.wait(timeout)? == Input::TimedOut {
            return Ok(0);
        }
        // Input is there (the read does not wait), or the read reports the hang-up.
        self.port.set_timeout(timeout).map_err(io::Error::from)?;
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.port.clear(serialport::ClearBuffer::Input).map_err(io::Error::from)
    }
}

/// An in-memory device: every frame written is handed to a closure that returns the reply
/// bytes, which the next reads deliver. Time is a shared virtual clock: a read that finds
/// nothing waits out its whole timeout by advancing the clock, so a silent device costs the
/// link its reply timeout in virtual time, as it would in real time.
pub mod mem {
    use super::*;
    use std::cell::Cell;
    use std::collections::VecDeque;
    use std::rc::Rc;

    /// The device side: gets each written chunk and the time, returns bytes to send back.
    pub type Responder = Box<dyn FnMut(&[u8], u64) -> Vec<u8>>;

    /// Virtual nanoseconds, shared by the transport and whoever drives it.
    pub type Clock = Rc<Cell<u64>>;

    /// A transport whose far end is a closure (the device under the test's control).
    pub struct MemTransport {
        responder: Responder,
        clock: Clock,
        pending: VecDeque<u8>,
        /// Every chunk written, in order.
        pub written: Vec<Vec<u8>>,
        /// When set, writes fail with this kind.
        pub fail_writes: Option<io::ErrorKind>,
    }

    impl MemTransport {
        /// A transport answering through `responder`, on its own clock starting at 0.
        pub fn new(responder: Responder) -> Self {
            Self::with_clock(responder, Clock::default())
        }

        /// A transport answering through `responder`, on `clock`.
        pub fn with_clock(responder: Responder, clock: Clock) -> Self {
            Self { responder, clock, pending: VecDeque::new(), written: Vec::new(), fail_writes: None }
        }

        /// The clock it runs on.
        pub fn clock(&self) -> &Clock {
            &self.clock
        }
    }

    impl Transport for MemTransport {
        fn now_ns(&self) -> u64 {
            self.clock.get()
        }

        fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
            if let Some(kind) = self.fail_writes {
                return Err(io::Error::from(kind));
            }
            self.written.push(bytes.to_vec());
            let reply = (self.responder)(bytes, self.clock.get());
            self.pending.extend(reply);
            Ok(())
        }

        fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
            if self.pending.is_empty() {
                let waited = u64::try_from(timeout.as_nanos()).unwrap_or(u64::MAX);
                self.clock.set(self.clock.get().saturating_add(waited));
                return Ok(0);
            }
            let mut n = 0;
            while n < buf.len() {
                match self.pending.pop_front() {
                    Some(b) => {
                        buf[n] = b;
                        n += 1;
                    }
                    None => break,
                }
            }
            Ok(n)
        }

        fn discard_input(&mut self) -> io::Result<()> {
            self.pending.clear();
            Ok(())
        }
    }
}
