//! Test-only helpers shared by the workspace's test suites. Only ever a dev-dependency.

pub mod alloc_count;

pub use alloc_count::{CountingAlloc, allocations_during};
