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

pub mod config;
pub mod daemon_loop;
pub mod mode;
pub mod node;
pub mod phase_lock;
pub mod ports;
pub mod process;
pub mod run;
pub mod schedule;
pub mod valid;

pub use config::{Cli, DaemonConfig, StartMode};
pub use daemon_loop::DaemonLoop;
pub use mode::{Effect, ManualRefusals, ManualVerdict, ModeMachine, SenderId};
pub use node::DaemonNode;
pub use phase_lock::PhaseLock;
pub use ports::DaemonPorts;
pub use process::Lightseekd;
pub use run::{BusError, DaemonError, run};
pub use schedule::Schedule;
pub use valid::{ControllerSource, DaemonConfigError, ValidDaemonConfig};
