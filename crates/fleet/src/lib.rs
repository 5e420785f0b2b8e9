//! `lightseek-fleet`: the fleet's pure logic (docs/fleet.md). No I/O, no clock, no network:
//! the fleet-link process gives it the bus records and the Zenoh samples, the deterministic
//! harness gives it the same from its simulated network, and both get the same answers.
//!
//! - [`wire`]: the version-1 fleet message, 64 bytes, and every rule a receiver checks;
//! - [`key`]: the Zenoh key expressions (state and liveliness per robot id);
//! - [`frame`]: odometry to the shared frame and back, and the drift bound;
//! - [`config`]: the fleet-link process's file, validated (pure, for `check-config`);
//! - [`link`]: this robot's message from its daemon's records, and the peers' messages
//!   checked, tracked and mapped into its controller frame.

pub mod config;
pub mod frame;
pub mod key;
pub mod link;
pub mod wire;

pub use frame::{DriftBound, SharedFrame};
pub use key::{KeyKind, parse_key};
pub use link::{LinkCore, LinkCounters, LinkParams, MAX_PEERS, Peer, Rejection};
pub use wire::{FleetMessage, MESSAGE_LEN, VERSION, WireError};
