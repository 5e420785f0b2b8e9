//! Tests that judge latency or overruns run as deployed, under SCHED_FIFO where the OS
//! permits, and judge them only then (DEVELOPERS.md).

use lightseek_runtime::rt::{self, RtSettings};

/// The test process' priority; the children it spawns afterwards inherit the policy.
pub const TEST_FIFO_PRIORITY: u8 = 40;

/// Puts the calling test thread, and the processes it spawns afterwards, under SCHED_FIFO.
/// Returns whether that is in force; if not, says why and that `judged` is not judged.
pub fn fifo_as_deployed(judged: &str) -> bool {
    let r = rt::apply(&RtSettings { fifo_priority: Some(TEST_FIFO_PRIORITY), ..RtSettings::default() });
    if !r.fifo {
        eprintln!("SCHED_FIFO refused ({:?}): {judged} not judged", r.warnings);
    }
    r.fifo
}
