//! The process runtime shared by sensor-driver, lightseekd, motor-bridge and tb3-sim: the
//! parts that touch the OS and are the same in every process, so each binary only wires its
//! own I/O. [`Process`] is the one process skeleton; a binary's `main` is
//! `lightseek_runtime::main::<MyProcess>()`.

pub mod clock;
pub mod config;
pub mod exit;
pub mod liveness;
pub mod logging;
pub mod process;
pub mod pty;
pub mod rt;
pub mod shutdown;
pub mod systemd;
pub mod tty;
pub mod wake;

pub use clock::{monotonic_ns, sleep_until_ns};
pub use config::{ConfigError, load_config};
pub use exit::{Exit, ExitReason, Reported};
pub use liveness::ProducerWatch;
pub use process::{Process, configure, main, run};
pub use shutdown::Shutdown;
pub use systemd::Systemd;
pub use wake::{WaitHow, Wake};
