//! The deterministic harness: the stack's own process loops (the sans-IO nodes of lightseekd,
//! motor-bridge, sensor-driver and tb3-sim) wired to a virtual clock, an in-memory bus and
//! in-memory serial links, with delivery delays and wake-up jitter drawn from a seeded model
//! fitted to what `lightseek bench` measures. Nothing here reads the OS clock or sleeps: a
//! run is a function of its configuration and seed (docs/deterministic.md).
//!
//! - [`clock`]: the virtual clock every part of a run shares;
//! - [`explore`]: seeded fault schedules, the invariants checked after every step, shrinking;
//! - [`fleet`]: N robots' whole stacks in one field and one virtual-time order;
//! - [`host`]: each process's loop on the harness;
//! - [`latency`]: the seeded latency model (bus delivery, event and timer wake-ups, serial lines);
//! - [`mission`]: a preset's run through the whole stack, judged as the bare tick's is;
//! - [`mem_bus`]: a topic with iceoryx2's buffer, overflow, history and publisher-gone events;
//! - [`pipe`]: a one-way byte link with delivery times (a serial line or a pty);
//! - [`runner`]: the whole stack as `simulate`'s, `matrix`'s and `sweep`'s runner;
//! - [`serial`]: a serial line between an emulated device and a host process;
//! - [`stack`]: one robot's whole stack, stepped poll by poll;
//! - [`stack_bus`]: one robot's topics;
//! - [`agenda`]: which loop runs next.

pub mod agenda;
pub mod clock;
pub mod explore;
pub mod fleet;
pub mod host;
pub mod latency;
pub mod mem_bus;
pub mod mission;
pub mod pipe;
pub mod runner;
pub mod serial;
pub mod stack;
pub mod stack_bus;

pub use agenda::Agenda;
pub use clock::SimClock;
pub use latency::{Hop, Latency, LatencyModel};
pub use mem_bus::{MemSubscriber, MemTopic};
pub use mission::{MissionError, MissionOptions, run_mission};
pub use pipe::BytePipe;
pub use runner::{FullStack, StackChoice, runner_for};
pub use stack::{LatencyKind, Proc, Stack, StackConfig, StackError};
pub use stack_bus::{SharedBus, StackBus};
