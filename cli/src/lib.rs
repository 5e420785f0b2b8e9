//! The `lightseek` ops tool's library: the replay of a recording through the daemon's tick,
//! which `lightseek replay` runs and the replay tests call directly.

pub mod replay;
