//! `lightseek-bus`: the transport every lightseek process links.
//!
//! - [`payload`], [`layout`]: the payload types, their flag bits and byte layouts, declared in
//!   `lightseek-msg` (no_std, no transport) and re-exported here with its `iceoryx2` feature
//!   (`ZeroCopySend`, `#[type_name]`), so `lightseek_bus::LightSample` is the same type;
//! - [`names`]: service names from a configurable prefix;
//! - [`qos`]: the QoS of every service, chosen in one place;
//! - [`events`]: the event ids of each topic's companion event service;
//! - [`open`]: open/create functions that apply exactly that QoS;
//! - [`port`]: [`TopicPublisher`]/[`TopicSubscriber`], pairing data and event ports;
//! - [`node`]: node/WaitSet creation and service discovery;
//! - [`time`]: what a stamp is (CLOCK_MONOTONIC ns, `lightseek-msg`'s, re-exported); the
//!   clock itself is the runtime's.
//!
//! iceoryx2 keeps its state in `/dev/shm` (shared memory, prefix `iox2_`) and
//! `/tmp/iceoryx2` (service and node metadata). Services disappear when the last node using
//! them is dropped; a crashed process' leftovers are removed by the next process that opens
//! the service (dead-node cleanup).

#[cfg(test)]
mod doc_tables;
pub mod events;
pub mod names;
pub mod node;
pub mod open;
pub mod port;
pub mod qos;
pub mod topic;

/// The iceoryx2 version this contract is built on; use it instead of a separate dependency
/// so every process links the same version.
pub use iceoryx2;

pub use events::EventSummary;
pub use lightseek_msg::time;
pub use lightseek_msg::{layout, payload};
pub use names::{BusPrefix, DEFAULT_PREFIX, Endpoint, NameError, PrefixError, ServiceNames};
pub use node::{Ipc, NodeError, create_node, create_waitset};
pub use open::{BusOpenError, OpenError};
pub use payload::{
    Battery, CommandFlags, CommandSource, EscTelemetry, EstimateFlags, FleetPeer, GradientEstimate, GroundTruth,
    Health, HealthState, LightFlags, LightSample, ManualCommand, ModeAction, ModeCause, ModeRequest, ModeState,
    OperatingMode, PeerFlags, ProcessKind, RequestResult, TelemetryFlags, WheelCommand, WheelState, WheelStateFlags,
};
pub use port::{Drained, Latest, ReceiveError, SendError, TopicPublisher, TopicSubscriber};
pub use topic::Topic;
