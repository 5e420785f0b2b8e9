//! Time on the bus: every stamp is CLOCK_MONOTONIC nanoseconds (0: none), so the processes
//! (and C/C++/Python peers using `clock_gettime(CLOCK_MONOTONIC)` or `time.monotonic_ns()`)
//! can subtract each other's values. The units, the daemon's late-tick contract and the
//! arithmetic on stamps live here; reading the clock is the runtime's
//! (`lightseek_runtime::clock::monotonic_ns`).

/// Nanoseconds per second.
pub const NS_PER_SEC: u64 = 1_000_000_000;
/// Nanoseconds per millisecond.
pub const NS_PER_MS: u64 = 1_000_000;
/// Nanoseconds per microsecond.
pub const NS_PER_US: u64 = 1_000;

/// The daemon's timing contract with the command's consumers: a tick may start up to
/// `period / LATE_TICK_DIVISOR` after its grid point, when it waits for a late light sample
/// (docs/bus.md, `WheelCommand`); the grid itself stays one period apart.
pub const LATE_TICK_DIVISOR: u64 = 8;

/// Nanoseconds from `earlier_ns` to `later_ns`; 0 if `later_ns` is not later.
///
/// Saturating because timestamps come from other processes and a zero ("none") or
/// out-of-order value must not wrap into a huge age.
pub const fn elapsed_ns(earlier_ns: u64, later_ns: u64) -> u64 {
    later_ns.saturating_sub(earlier_ns)
}

/// Converts nanoseconds to seconds as `f64` (for logs, reports and the control law's dt).
pub fn ns_to_secs(ns: u64) -> f64 {
    ns as f64 / NS_PER_SEC as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elapsed_saturates() {
        assert_eq!(elapsed_ns(10, 25), 15);
        assert_eq!(elapsed_ns(25, 10), 0);
        assert_eq!(elapsed_ns(0, 0), 0);
    }

    #[test]
    fn ns_to_secs_converts() {
        assert_eq!(ns_to_secs(1_500_000_000), 1.5);
        assert_eq!(ns_to_secs(0), 0.0);
    }
}
