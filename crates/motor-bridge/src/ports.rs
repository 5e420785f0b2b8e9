//! Everything [`crate::node::BridgeNode`] does outside itself, none of it blocking: the bus
//! (command in, WheelState and Health out, the dead-node scan), opening the device's transport,
//! the host's clock for time stamps, and systemd. The binary implements it on iceoryx2 and a
//! serial port ([`crate::bridge`]); the deterministic harness on its in-memory bus, virtual
//! clock and emulated devices.

use lightseek_bus::{Battery, EventSummary, Health, WheelCommand, WheelState};

use crate::transport::Transport;

/// The bridge loop's non-blocking I/O.
pub trait BridgePorts {
    /// The byte pipe a reconnect opens (a serial port in the binary).
    type Transport: Transport;
    /// Why a bus operation or an open failed, for the log.
    type Error: std::fmt::Display;

    /// True once a stop is requested (SIGTERM / SIGINT in the binary).
    fn stop_requested(&mut self) -> bool;

    /// Drains the command topic's events (publisher gone or dead, samples sent), including
    /// those the host's last wait already drained.
    ///
    /// # Errors
    /// The subscription failed (the loop stops with [`lightseek_runtime::Exit::Bus`]).
    fn take_command_events(&mut self) -> Result<EventSummary, Self::Error>;

    /// The newest WheelCommand waiting, older ones dropped; `None` if none is waiting.
    ///
    /// # Errors
    /// The subscription failed (the loop stops with [`lightseek_runtime::Exit::Bus`]).
    fn receive_latest_command(&mut self) -> Result<Option<WheelCommand>, Self::Error>;

    /// Cleans up dead nodes (their publishers' "dead" events then reach the command
    /// listener); returns how many were found.
    fn scan_dead_nodes(&mut self) -> u64;

    /// Publishes a WheelState (the port numbers it).
    ///
    /// # Errors
    /// Publishing failed.
    fn send_state(&mut self, state: WheelState) -> Result<(), Self::Error>;

    /// Publishes a Health record (the port numbers it).
    ///
    /// # Errors
    /// Publishing failed.
    fn send_health(&mut self, health: Health) -> Result<(), Self::Error>;

    /// True when the host publishes the battery: the bridge then reads the OpenCR's battery
    /// registers once a second. A host without a battery topic keeps this default, and no
    /// battery transaction is made (the deterministic harness: no process of the stack reads
    /// the battery, and its seeded missions keep their exact timing).
    fn battery_wanted(&mut self) -> bool {
        false
    }

    /// Publishes the device's battery reading (the port numbers it); called only when
    /// [`Self::battery_wanted`].
    ///
    /// # Errors
    /// Publishing failed.
    fn send_battery(&mut self, _battery: Battery) -> Result<(), Self::Error> {
        Ok(())
    }

    /// Opens the device's transport (at startup and on every reconnect attempt).
    ///
    /// # Errors
    /// The port cannot be opened.
    fn open_transport(&mut self) -> Result<Self::Transport, Self::Error>;

    /// The host's clock now, for what happens after a poll began: the time stamps of
    /// published samples (`WheelState::t_ns`, `Health::t_ns`, and the health cadence read
    /// with them), the end of a device cycle and of a failed startup attempt (transactions
    /// take time). CLOCK_MONOTONIC in the binary; the same virtual clock as the transport's
    /// in the harness.
    fn now_ns(&mut self) -> u64;

    /// The device passed its check and the loop starts serving (sd_notify READY).
    fn ready(&mut self);

    /// A cycle went well (the systemd watchdog keep-alive, which paces itself).
    fn keep_alive(&mut self);
}
