//! A serial line between an emulated device (the world's side) and a host process (the
//! sensor-driver's port, the motor-bridge's transport), in memory: two byte pipes with
//! delivery times drawn from the latency model, whether the cable is plugged in, and whether
//! the host has the port open. Both ends hold the same [`SharedLine`].

use std::cell::RefCell;
use std::io;
use std::rc::Rc;
use std::time::Duration;

use crate::clock::SimClock;
use crate::latency::{Hop, LatencyModel};
use crate::pipe::BytePipe;

/// Unread bytes a Linux pty holds in one direction.
pub const PTY_CAPACITY: usize = 4095;
/// Linux's EIO: what a read of a hung-up pty returns.
const EIO: i32 = 5;

/// One serial line's state.
#[derive(Debug)]
pub struct SerialLine {
    to_host: BytePipe,
    to_device: BytePipe,
    plugged: bool,
    host_open: bool,
    latency: LatencyModel,
}

/// A line shared by its two ends.
pub type SharedLine = Rc<RefCell<SerialLine>>;

impl SerialLine {
    /// A plugged line with nothing open, delays drawn from `latency`.
    pub fn shared(latency: LatencyModel) -> SharedLine {
        Rc::new(RefCell::new(SerialLine {
            to_host: BytePipe::new(PTY_CAPACITY),
            to_device: BytePipe::new(PTY_CAPACITY),
            plugged: true,
            host_open: false,
            latency,
        }))
    }

    /// True while the cable is in.
    pub fn plugged(&self) -> bool {
        self.plugged
    }

    /// True while a host has the port open.
    pub fn host_open(&self) -> bool {
        self.host_open
    }

    /// When the next byte for the host becomes readable.
    pub fn next_to_host_ns(&self) -> Option<u64> {
        self.to_host.next_visible_ns()
    }

    /// When the next byte for the device becomes readable.
    pub fn next_to_device_ns(&self) -> Option<u64> {
        self.to_device.next_visible_ns()
    }
}

/// The world's end of a line (implements `lightseek_tb3_sim::link::SerialLink`).
#[derive(Debug, Clone)]
pub struct DeviceEnd {
    line: SharedLine,
    clock: SimClock,
}

impl DeviceEnd {
    /// The device side of `line`.
    pub fn new(line: SharedLine, clock: SimClock) -> Self {
        DeviceEnd { line, clock }
    }
}

impl lightseek_tb3_sim::link::SerialLink for DeviceEnd {
    type Error = io::Error;

    fn host_present(&mut self) -> bool {
        self.line.borrow().host_open
    }

    fn discard(&mut self) {
        let mut l = self.line.borrow_mut();
        l.to_host.clear();
        l.to_device.clear();
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<usize, io::Error> {
        Ok(self.line.borrow_mut().to_device.read(self.clock.now_ns(), buf))
    }

    fn write(&mut self, bytes: &[u8]) -> Result<usize, io::Error> {
        let now = self.clock.now_ns();
        let mut l = self.line.borrow_mut();
        if !l.host_open {
            // Nobody reading: a pty without a reader takes the bytes and loses them.
            return Ok(bytes.len());
        }
        let visible = now + l.latency.draw(Hop::SerialToHost);
        Ok(if l.to_host.write(bytes, visible) { bytes.len() } else { 0 })
    }

    fn unplug(&mut self) {
        let mut l = self.line.borrow_mut();
        l.plugged = false;
        l.to_host.clear();
        l.to_device.clear();
    }

    fn replug(&mut self) -> Result<(), io::Error> {
        let mut l = self.line.borrow_mut();
        l.plugged = true;
        l.host_open = false;
        Ok(())
    }
}

/// The host's end of a line: open, non-blocking read, write, close.
#[derive(Debug, Clone)]
pub struct HostEnd {
    line: SharedLine,
    clock: SimClock,
    /// The line this handle opened was unplugged since (reads fail as a hung-up tty's do).
    opened_plugged: bool,
}

impl HostEnd {
    /// The host side of `line`.
    pub fn new(line: SharedLine, clock: SimClock) -> Self {
        HostEnd { line, clock, opened_plugged: false }
    }

    /// Opens the port: fails while unplugged (the path is gone) or already open elsewhere.
    pub fn open(&mut self) -> io::Result<()> {
        let mut l = self.line.borrow_mut();
        if !l.plugged {
            return Err(io::ErrorKind::NotFound.into());
        }
        l.host_open = true;
        self.opened_plugged = true;
        Ok(())
    }

    /// Closes the port.
    pub fn close(&mut self) {
        self.line.borrow_mut().host_open = false;
        self.opened_plugged = false;
    }

    /// What is readable now, without waiting: `WouldBlock` when nothing is, EIO (as a
    /// hung-up pty answers) once the cable was pulled.
    pub fn read_now(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let now = self.clock.now_ns();
        let mut l = self.line.borrow_mut();
        if !l.plugged || !l.host_open {
            return Err(io::Error::from_raw_os_error(EIO));
        }
        match l.to_host.read(now, buf) {
            0 => Err(io::ErrorKind::WouldBlock.into()),
            n => Ok(n),
        }
    }

    /// Writes every byte; fails once the cable was pulled.
    pub fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let now = self.clock.now_ns();
        let mut l = self.line.borrow_mut();
        if !l.plugged || !l.host_open {
            return Err(io::ErrorKind::BrokenPipe.into());
        }
        let visible = now + l.latency.draw(Hop::SerialToDevice);
        if l.to_device.write(bytes, visible) { Ok(()) } else { Err(io::ErrorKind::WouldBlock.into()) }
    }

    /// Drops unread input (`tcflush`).
    pub fn discard_input(&mut self) {
        self.line.borrow_mut().to_host.clear();
    }

    /// The shared clock.
    pub fn clock(&self) -> &SimClock {
        &self.clock
    }

    /// The line.
    pub fn line(&self) -> &SharedLine {
        &self.line
    }
}

/// Lets the device side run up to a time (the world serving the motor line), so a host's
/// blocking transaction gets its reply within the same poll.
pub type DeviceRunner = Rc<dyn Fn(u64)>;

/// The motor-bridge's transport on a line: a read waits, in virtual time, for the device to
/// answer (running it through [`DeviceRunner`]) or for its timeout to pass.
pub struct MotorTransport {
    end: HostEnd,
    runner: DeviceRunner,
}

impl std::fmt::Debug for MotorTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MotorTransport").field("end", &self.end).finish_non_exhaustive()
    }
}

impl MotorTransport {
    /// A transport on an opened host end.
    pub fn new(end: HostEnd, runner: DeviceRunner) -> Self {
        MotorTransport { end, runner }
    }
}

impl Drop for MotorTransport {
    fn drop(&mut self) {
        self.end.close();
    }
}

impl lightseek_motor_bridge::transport::Transport for MotorTransport {
    fn now_ns(&self) -> u64 {
        self.end.clock().now_ns()
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.end.write_all(bytes)
    }

    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let clock = self.end.clock().clone();
        let deadline = clock.now_ns().saturating_add(timeout.as_nanos() as u64);
        // The device was run for bytes arriving at this time (it may leave some unread).
        let mut ran_for: Option<u64> = None;
        loop {
            match self.end.read_now(buf) {
                Ok(n) => return Ok(n),
                Err(e) if e.kind() != io::ErrorKind::WouldBlock => return Err(e),
                Err(_) => {}
            }
            // Nothing yet: let the device take what is on its way, then wait for its reply.
            let (to_device, to_host) = {
                let l = self.end.line().borrow();
                (l.next_to_device_ns(), l.next_to_host_ns())
            };
            if let Some(t) = to_device.filter(|t| *t <= deadline && ran_for != Some(*t)) {
                clock.advance_to(t);
                (self.runner)(t);
                ran_for = Some(t);
                continue;
            }
            match to_host {
                Some(t) if t <= deadline => clock.advance_to(t),
                _ => {
                    clock.advance_to(deadline);
                    return Ok(0);
                }
            }
        }
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.end.discard_input();
        Ok(())
    }
}
