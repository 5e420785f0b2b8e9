//! A light port as the sensor-driver's loop reads it: open the device, read what it has
//! without waiting, close it. The serial port (`lightseek_sensor_driver::link::Link`) and the
//! deterministic harness's in-memory light line implement it; what the bytes mean (the
//! `$LUX` line) is the driver's business, not the port's.

use std::io;

/// One light sensor's byte stream, opened and closed by the driver.
pub trait LightPort {
    /// Why an open failed (naming the port).
    type OpenError;

    /// One attempt to open the device; on success later reads go to it.
    ///
    /// # Errors
    /// The device is missing, busy or refused.
    fn open_port(&mut self) -> Result<(), Self::OpenError>;

    /// Reads what the open device has, without waiting: `WouldBlock` (or `TimedOut`) when
    /// nothing is there, `Ok(0)` or another error when the device is gone. Never called
    /// while no device is open.
    ///
    /// # Errors
    /// Nothing there yet, or the device is gone.
    fn read_port(&mut self, buf: &mut [u8]) -> io::Result<usize>;

    /// Closes the device (after a loss, and on shutdown).
    fn close_port(&mut self);

    /// The device path, for logs.
    fn port_name(&self) -> &str;
}
