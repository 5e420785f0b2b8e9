//! What the daemon's loop ([`crate::DaemonNode`]) asks of the world outside it: the bus
//! topics it reads and writes, the dead-node scan, and a clock for the stamps on what it
//! publishes. Every method returns at once; none waits. The binary implements it on iceoryx2
//! ([`crate::run()`]), the deterministic harness on its in-memory bus and virtual clock.

use lightseek_bus::{
    Drained, EscTelemetry, EventSummary, FleetPeer, GradientEstimate, Health, LightSample, ManualCommand, ModeRequest,
    ModeState, WheelCommand, WheelState,
};

use crate::mode::SenderId;

/// The daemon's non-blocking I/O.
pub trait DaemonPorts {
    /// A bus error; the loop logs it (rate-limited) and carries on.
    type Error: std::fmt::Display;

    /// The host's clock now (CLOCK_MONOTONIC in the binary, virtual time in the harness),
    /// for stamps only: `WheelCommand::t_ns`, `EscTelemetry::t_ns`, `EscTelemetry::tick_cost_ns`
    /// (this clock read after the command's send, minus the tick's `now_ns`) and the last
    /// health sample's `t_ns` on the way out. No decision of the loop uses it, so a harness
    /// may return the tick's time plus a modelled cost.
    fn now_ns(&mut self) -> u64;

    /// Every light sample received since the last drain into `buf`, oldest first (the
    /// newest `buf.len()` when more came; `Drained::dropped` counts the rest).
    fn drain_light(&mut self, buf: &mut [LightSample]) -> Result<Drained, Self::Error>;

    /// The light topic's events since the last take (samples sent, the publisher connected,
    /// disconnected or found dead), clearing them.
    fn take_light_events(&mut self) -> Result<EventSummary, Self::Error>;

    /// The newest wheel state received since the last call (older ones are dropped), `None`
    /// when nothing new came.
    fn receive_wheels(&mut self) -> Result<Option<WheelState>, Self::Error>;

    /// Publishes a command (the port numbers its `seq`).
    fn send_command(&mut self, command: WheelCommand) -> Result<(), Self::Error>;

    /// `seq` of the last command published: how many were published, for health.
    fn commands_published(&self) -> u64;

    /// Publishes a telemetry sample.
    fn send_telemetry(&mut self, telemetry: EscTelemetry) -> Result<(), Self::Error>;

    /// Publishes the controller's estimate record (`estimate`, after each tick that ran the
    /// controller; the port numbers its `seq`).
    fn send_estimate(&mut self, estimate: GradientEstimate) -> Result<(), Self::Error>;

    /// Every fleet report (`fleet_peer`) received since the last drain into `buf`, oldest
    /// first, as [`DaemonPorts::drain_light`].
    fn drain_peers(&mut self, buf: &mut [FleetPeer]) -> Result<Drained, Self::Error>;

    /// Publishes a health sample.
    fn send_health(&mut self, health: Health) -> Result<(), Self::Error>;

    /// The oldest mode request not yet taken (`mode_request`), `None` when there is none.
    fn receive_request(&mut self) -> Result<Option<ModeRequest>, Self::Error>;

    /// The oldest manual command not yet taken (`manual_cmd`) with its sender's bus identity
    /// (iceoryx2's publisher id of the sample), `None` when there is none.
    fn receive_manual(&mut self) -> Result<Option<(SenderId, ManualCommand)>, Self::Error>;

    /// Publishes the operating mode (`mode`).
    fn send_mode(&mut self, state: ModeState) -> Result<(), Self::Error>;

    /// Asks the bus to clean up every dead node, so that a dead light publisher's
    /// `PUBLISHER_DEAD` event reaches the light topic's listener; how many were cleaned up.
    fn scan_dead_nodes(&mut self) -> u64;
}
