//! The device ends the world loop talks through, as traits another crate can implement: a
//! serial link (the light sensor's and the motor device's port) and the emulated sensor
//! board. The binary implements them on pseudo-terminals and the `avr-board` child
//! (`world_loop`), the deterministic harness on in-memory pipes. None of them waits or
//! reads a clock on the loop's behalf; [`LinkState`] is the loop's own view of a link.

/// The simulator's end of one serial port: a byte pipe that a host (the sensor-driver, the
/// motor-bridge) opens and closes. Every call returns at once.
pub trait SerialLink {
    /// Why the link failed; it ends the run.
    type Error: std::fmt::Display;

    /// True if a host has the port open now. Asked only while plugged.
    fn host_present(&mut self) -> bool;

    /// The host went away: drops whatever is buffered in both directions, so the next
    /// host does not get stale bytes.
    fn discard(&mut self);

    /// Moves what the host wrote into `buf`; 0 when nothing is there. Called only while
    /// plugged.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error>;

    /// Writes what the port accepts now of `bytes` (a prefix); 0 when it is full. Called
    /// only while plugged.
    fn write(&mut self, bytes: &[u8]) -> Result<usize, Self::Error>;

    /// Pulls the cable: the host's port goes away (reads fail, the path vanishes).
    fn unplug(&mut self);

    /// Plugs a new port in behind the same path.
    fn replug(&mut self) -> Result<(), Self::Error>;
}

/// The emulated sensor board (the shipped sketch on an emulated Uno, `--sensor firmware-*`)
/// as the world loop drives it: the light it sees, its faults, and its UART bytes. It runs
/// on its own clock (a real-time child process in the binary), so only its inputs are the
/// loop's decisions.
pub trait SensorBoard {
    /// Why the board failed (it died); it ends the run.
    type Error: std::fmt::Display;

    /// The light at the sensor now [lx].
    fn set_light(&mut self, lux: f64) -> Result<(), Self::Error>;

    /// The reset button.
    fn reset(&mut self) -> Result<(), Self::Error>;

    /// USB power on (boots it) or off.
    fn power(&mut self, on: bool) -> Result<(), Self::Error>;

    /// The sensor stops answering on its bus (true) or is back (false).
    fn sensor_silent(&mut self, silent: bool) -> Result<(), Self::Error>;

    /// The sensor stuck with its value held (true), or working again (false).
    fn freeze(&mut self, frozen: bool) -> Result<(), Self::Error>;

    /// UART bytes the board sent since the last call; 0 when none.
    fn read_uart(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error>;
}

/// A change in host presence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReaderChange {
    /// As before.
    None,
    /// A host opened the port.
    Connected,
    /// The host closed it.
    Disconnected,
}

/// Whether a link is plugged in and whether a host had it open at the last look.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkState {
    plugged: bool,
    reader: bool,
}

impl Default for LinkState {
    fn default() -> Self {
        Self::new()
    }
}

impl LinkState {
    /// Plugged, no host seen yet.
    pub const fn new() -> Self {
        Self { plugged: true, reader: false }
    }

    /// True unless unplugged.
    pub fn plugged(&self) -> bool {
        self.plugged
    }

    /// True if a host was present at the last [`Self::poll_reader`].
    pub fn reader(&self) -> bool {
        self.reader
    }

    /// Asks `link` whether a host is there; on a disconnect, drops what was left buffered.
    pub fn poll_reader<L: SerialLink + ?Sized>(&mut self, link: &mut L) -> ReaderChange {
        let now = self.plugged && link.host_present();
        let change = match (self.reader, now) {
            (false, true) => ReaderChange::Connected,
            (true, false) => {
                if self.plugged {
                    link.discard();
                }
                ReaderChange::Disconnected
            }
            _ => ReaderChange::None,
        };
        self.reader = now;
        change
    }

    /// Unplugs `link`.
    pub fn unplug<L: SerialLink + ?Sized>(&mut self, link: &mut L) {
        link.unplug();
        self.plugged = false;
        self.reader = false;
    }

    /// Replugs `link`.
    pub fn replug<L: SerialLink + ?Sized>(&mut self, link: &mut L) -> Result<(), L::Error> {
        link.replug()?;
        self.plugged = true;
        self.reader = false;
        Ok(())
    }
}
