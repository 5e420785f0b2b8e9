//! `lightseek-record`: `lightseek record`, the stack's fourth process. A pure bus subscriber
//! that writes every topic to MCAP (JSON messages whose JSON Schema is the bus's own layout
//! table) plus derived channels Foxglove shows without setup (odometry pose and path, the
//! lamp and true path in the simulator, light, a, J, the gradient estimate, commands,
//! health), one file per run under a state directory, and serves the same log calls live
//! over the Foxglove WebSocket protocol (read-only, loopback by default).
//!
//! - [`clock`]: bus stamps (CLOCK_MONOTONIC) to Unix-epoch log times;
//! - [`json`]: payload <-> JSON and the schemas, the bus-layout fingerprint;
//! - [`topics`]: the recording's channel names;
//! - [`derive`]: odometry, paths, lamp, frames;
//! - [`recorder`]: the log calls, one per bus topic;
//! - [`files`]: file names, the size caps, the full-disk guard;
//! - [`live`]: the WebSocket server and its subprotocol front;
//! - [`sinks`]: the MCAP file (runs, parts, flushing) and the live view;
//! - [`process`]: the process (config, flags, the bus loop);
//! - [`recover`]: repairing a file whose recorder died (no summary, no footer);
//! - [`read`]: reading a recording back for replay and plot.

pub mod clock;
pub mod derive;
pub mod files;
pub mod in_process;
pub mod json;
pub mod live;
pub mod process;
pub mod read;
pub mod recorder;
pub mod recover;
pub mod sinks;
pub mod topics;

pub use in_process::{InProcess, InProcessError};
pub use live::LiveOptions;
pub use process::{RecordCli, RecordConfig, RecordProcess, Started, ValidRecordConfig, record};
pub use read::{ReadError, Recording, open};
