//! lightseekd: the control daemon. The tick itself is `lightseek_control::Control`; this
//! crate is the daemon around it:
//! - [`config`]: the file and the flags as written ([`DaemonConfig`], [`Cli`]);
//! - [`valid`]: validation into [`ValidDaemonConfig`] (controller from a preset or
//!   `[controller]`, the daemon-level overrides, and which one wins);
//! - [`daemon_loop`]: [`DaemonLoop::step`], the per-tick input handling without bus or clock,
//!   the entry point for tests that drive the daemon's own code path;
//! - [`mode`]: [`ModeMachine`], the operating modes (paused, seeking, manual, found), the
//!   requests, the manual path and its deadman (docs/operating.md);
//! - [`schedule`]: absolute deadlines and overrun accounting, without a clock;
//! - [`phase_lock`]: the schedule's lock to the light samples' arrival (bounded phase steps);
//! - [`node`]: [`DaemonNode`], the whole loop (schedule, late wait, phase lock, dead-node
//!   scan, light-gone, health cadence) as a sans-IO state machine polled with the time;
//! - [`ports`]: [`DaemonPorts`], the non-blocking I/O the node asks of its host;
//! - [`mod@run`]: the real host: iceoryx2 ports, CLOCK_MONOTONIC, the waits;
//! - [`process`]: [`Lightseekd`], the daemon on the runtime's process skeleton.
//!
//! Everything but [`config`] and [`valid`] needs the bus or the runtime and sits behind the
//! default feature `process`: with `default-features = false` the crate is the config and its
//! validation only (lightseek-config and lightseek-control, no iceoryx2), what the fuzz
//! targets link.

pub mod config;
#[cfg(feature = "process")]
pub mod daemon_loop;
#[cfg(feature = "process")]
pub mod mode;
#[cfg(feature = "process")]
pub mod node;
#[cfg(feature = "process")]
pub mod phase_lock;
#[cfg(feature = "process")]
pub mod ports;
#[cfg(feature = "process")]
pub mod process;
#[cfg(feature = "process")]
pub mod run;
#[cfg(feature = "process")]
pub mod schedule;
pub mod valid;

pub use config::{Cli, DaemonConfig, StartMode};
#[cfg(feature = "process")]
pub use daemon_loop::{DaemonLoop, PEER_BUFFER};
#[cfg(feature = "process")]
pub use mode::{Effect, ManualRefusals, ManualVerdict, ModeMachine, SenderId};
#[cfg(feature = "process")]
pub use node::DaemonNode;
#[cfg(feature = "process")]
pub use phase_lock::PhaseLock;
#[cfg(feature = "process")]
pub use ports::DaemonPorts;
#[cfg(feature = "process")]
pub use process::Lightseekd;
#[cfg(feature = "process")]
pub use run::{BusError, DaemonError, run};
#[cfg(feature = "process")]
pub use schedule::Schedule;
pub use valid::{ControllerSource, DaemonConfigError, ValidDaemonConfig};
