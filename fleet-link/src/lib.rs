//! `fleet-link`: the one lightseek process that links Zenoh (docs/fleet.md). It runs
//! `lightseek_fleet::LinkCore` (the same code the deterministic harness runs) between the
//! robot's bus and the network.
//!
//! - [`bus`]: `estimate` and `mode` in, `fleet_peer` out, nothing else;
//! - [`net`]: the Zenoh session, this robot's publisher and token, the fleet's subscriptions;
//! - [`run`]: the loop;
//! - [`process`]: the command line and the process skeleton (the config is
//!   `lightseek_fleet::config`'s);
//! - [`status`]: `fleet-link status`, the fleet seen from any machine.

pub mod bus;
pub mod net;
pub mod process;
pub mod run;
pub mod status;
