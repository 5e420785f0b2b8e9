//! What the world loop ([`crate::node::WorldNode`]) asks of the world outside it: its two
//! serial links, the emulated sensor board if there is one, the bus topics and logs it
//! writes, the watchdog ping, and a clock for stamps. Every method returns at once; none
//! waits. The binary implements it on ptys, iceoryx2 and files (`world_loop`), the
//! deterministic harness on in-memory pipes and bus under virtual time.

use lightseek_bus::Health;
use lightseek_bus::payload::GroundTruth;

use crate::link::{SensorBoard, SerialLink};

/// The world loop's non-blocking I/O. An `Err` from any method ends the run (the binary maps
/// it to an exit code); a failure the run survives (a bus publish) is the host's to count.
pub trait WorldPorts {
    /// Why an I/O failed.
    type Error: std::fmt::Display;
    /// The light sensor's port.
    type Light: SerialLink<Error = Self::Error>;
    /// The motor device's port.
    type Motor: SerialLink<Error = Self::Error>;

    /// The light sensor's port.
    fn light(&mut self) -> &mut Self::Light;

    /// The motor device's port.
    fn motor(&mut self) -> &mut Self::Motor;

    /// The emulated sensor board, where the light source is one
    /// ([`crate::node::LightSource::Board`]); none by default (its lines are then never sent).
    fn board(&mut self) -> Option<&mut dyn SensorBoard<Error = Self::Error>> {
        None
    }

    /// The host's clock (CLOCK_MONOTONIC, or virtual ns). For stamps: the timing log's
    /// `t_ns` (a light write's start, a motor read's end) and the start-up Health's `t_ns`.
    /// One measure uses it too: an iteration's end, read after its work, is what counts an
    /// overrun (ended more than a period past its deadline; the next deadline is then a
    /// period from that end). A harness returns the virtual time, or that plus a modelled
    /// cost.
    fn now_ns(&mut self) -> u64;

    /// One ground-truth record (100 Hz): the bus sample and the CSV row, if any.
    fn send_truth(&mut self, row: &GroundTruth) -> Result<(), Self::Error>;

    /// One Health record.
    fn send_health(&mut self, health: &Health) -> Result<(), Self::Error>;

    /// The light line with `device_seq` was fully written at `t_ns` (the timing log).
    fn line_written(&mut self, device_seq: u32, t_ns: u64) -> Result<(), Self::Error>;

    /// A wheel-command write was read from the motor port at `t_ns` (the timing log).
    fn command_received(&mut self, t_ns: u64) -> Result<(), Self::Error>;

    /// Once a second and at the end: writes the buffered CSV and timing rows out.
    fn flush_logs(&mut self) -> Result<(), Self::Error>;

    /// Once a second, after the Health record: the service manager's watchdog ping.
    fn keep_alive(&mut self);
}
