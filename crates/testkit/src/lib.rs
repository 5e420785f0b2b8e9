//! Test-only helpers shared by the workspace's test suites. Only ever a dev-dependency.
//!
//! - [`process`]: a workspace binary as a child ([`process::Spawn`], [`process::TestProcess`]):
//!   clean environment, captured output, signals, waits with timeouts, stopped on drop;
//! - `pty` (feature `pty`): pseudo-terminal devices (`pty::Pty`, on
//!   `lightseek_runtime::pty`'s pairs and raw mode), a re-pointable port symlink
//!   (`pty::PortLink`) and reads with timeouts (`pty::Terminal`);
//! - `bus` (feature `bus`): a unique service prefix per test, ports, receiving with timeouts;
//! - `rt` (feature `rt`): a test's processes under SCHED_FIFO, as deployed, where permitted;
//! - [`dxl`]: an independent Dynamixel 2.0 client (own CRC and encoder) to drive the fakes;
//! - [`wait`]: [`wait_until`] a condition holds, naming it when it does not;
//! - [`or_panic`]: [`ok`] and [`OrPanic`], unwrapping with the error's message;
//! - [`lock`]: a cross-process lock for tests that must not overlap;
//! - [`net`]: [`net::free_tcp_port`], a localhost port for a test's server;
//! - [`temp`]: [`temp_dir`], a named temp dir removed on drop;
//! - [`alloc_count`]: a counting allocator, to assert "no allocation per tick".

pub mod alloc_count;
#[cfg(feature = "bus")]
pub mod bus;
pub mod dxl;
pub mod lock;
pub mod net;
pub mod or_panic;
pub mod process;
#[cfg(feature = "pty")]
pub mod pty;
#[cfg(feature = "rt")]
pub mod rt;
pub mod temp;
pub mod wait;

pub use alloc_count::{CountingAlloc, allocations_during};
pub use or_panic::{OrPanic, ok};
pub use temp::temp_dir;
pub use wait::{Deadline, POLL, try_wait_until, wait_until};
