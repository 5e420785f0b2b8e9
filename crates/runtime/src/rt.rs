//! Optional real-time settings: SCHED_FIFO, mlockall, CPU affinity. Each one the OS refuses
//! is reported as a warning and the process runs on normally. The settings and their rule are
//! `lightseek-config`'s (`[rt]`, re-exported here); applying them is here.

use std::num::NonZeroU64;

use rustix::mm::{MlockAllFlags, mlockall};
use rustix::thread::{CpuSet, sched_setaffinity, set_current_timer_slack};

pub use lightseek_config::rt::{FifoPriority, RtSettings};

/// What was applied and what the OS refused.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct RtReport {
    /// SCHED_FIFO is in force.
    pub fifo: bool,
    /// All pages are locked in memory.
    pub mlocked: bool,
    /// The process is pinned to the requested CPU.
    pub pinned: bool,
    /// One line per setting the OS refused, for the log.
    pub warnings: Vec<String>,
}

fn os_error(what: &str, e: &std::io::Error) -> String {
    format!("{what} refused: {e}; running without it")
}

/// Applies the settings to the calling thread/process.
pub fn apply(s: &RtSettings) -> RtReport {
    let mut r = RtReport::default();
    if let Some(cpu) = s.cpu {
        if cpu < CpuSet::MAX_CPU {
            let mut set = CpuSet::new();
            set.set(cpu);
            match sched_setaffinity(None, &set) {
                Ok(()) => r.pinned = true,
                Err(e) => r.warnings.push(os_error(&format!("pinning to CPU {cpu}"), &e.into())),
            }
        } else {
            r.warnings.push(format!("CPU {cpu} does not exist; not pinned"));
        }
    }
    if s.mlockall {
        match mlockall(MlockAllFlags::CURRENT | MlockAllFlags::FUTURE) {
            Ok(()) => r.mlocked = true,
            Err(e) => r.warnings.push(os_error("mlockall", &e.into())),
        }
    }
    if let Some(prio) = s.fifo_priority {
        match set_fifo(prio.clamp(1, 99)) {
            Ok(()) => r.fifo = true,
            Err(e) => r.warnings.push(os_error(&format!("SCHED_FIFO priority {prio}"), &e)),
        }
    }
    r
}

/// SCHED_FIFO at `priority` (1..=99) for the calling thread. Neither rustix nor nix wraps
/// sched_setscheduler, so this is the workspace's one raw libc call for it. Async-signal-safe
/// (one syscall, errno read back, no allocation): a `pre_exec` hook may call it.
///
/// # Errors
/// The kernel refused (no CAP_SYS_NICE or RLIMIT_RTPRIO, or a priority out of range).
pub fn set_fifo(priority: u8) -> std::io::Result<()> {
    let param = libc::sched_param { sched_priority: i32::from(priority) };
    // SAFETY: `param` is a valid, initialised sched_param that outlives the call, which only
    // reads it; pid 0 is the calling thread.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Asks the kernel to wake the calling thread's timed sleeps on time instead of up to its
/// default 50 us timer slack late (SCHED_FIFO threads get no slack anyway). For loops whose
/// deadline is a latency: the daemon's tick, the bridge's wake-up before a command. Returns
/// false if the kernel refused (the loop then runs with the default slack).
pub fn tight_timer_slack() -> bool {
    set_current_timer_slack(Some(NonZeroU64::MIN)).is_ok()
}
