//! CLOCK_MONOTONIC nanosecond timestamps.
//!
//! Every timestamp on the bus comes from this clock so that the sensor driver, the daemon and
//! the motor bridge (and C/C++/Python peers using `clock_gettime(CLOCK_MONOTONIC)` or
//! `time.monotonic_ns()`) can subtract each other's values. `std::time::Instant` would use the
//! same clock on Linux but does not expose the raw value, so we call `clock_gettime` directly
//! (rustix, through the vDSO as libc would).

use rustix::time::{ClockId, DynamicClockId, clock_gettime_dynamic};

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

/// Current CLOCK_MONOTONIC time in nanoseconds.
///
/// Returns 0 (the bus' "no timestamp" value) only if the kernel rejects the call, which
/// `clock_gettime` documents only for an invalid clock id or pointer, neither possible here.
pub fn monotonic_ns() -> u64 {
    // The fallible form: rustix's `clock_gettime` panics where the kernel refuses.
    match clock_gettime_dynamic(DynamicClockId::Known(ClockId::Monotonic)) {
        Ok(ts) => timespec_to_ns(ts.tv_sec, ts.tv_nsec),
        Err(_) => 0,
    }
}

/// Converts a `timespec` (seconds, nanoseconds) to nanoseconds, clamping negatives to 0.
fn timespec_to_ns(sec: i64, nsec: i64) -> u64 {
    let sec = u64::try_from(sec).unwrap_or(0);
    let nsec = u64::try_from(nsec).unwrap_or(0);
    sec.saturating_mul(NS_PER_SEC).saturating_add(nsec)
}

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
    fn monotonic_ns_is_nonzero_and_never_goes_back() {
        let mut last = monotonic_ns();
        assert!(last > 0);
        for _ in 0..10_000 {
            let now = monotonic_ns();
            assert!(now >= last, "clock went back: {now} < {last}");
            last = now;
        }
    }

    #[test]
    fn monotonic_ns_matches_std_instant_rate() {
        // Both read CLOCK_MONOTONIC on Linux: over a busy interval the two deltas agree to
        // well under a millisecond.
        let t0 = monotonic_ns();
        let i0 = std::time::Instant::now();
        while i0.elapsed() < std::time::Duration::from_millis(20) {}
        let d_instant = u64::try_from(i0.elapsed().as_nanos()).unwrap_or(u64::MAX);
        let d_clock = elapsed_ns(t0, monotonic_ns());
        assert!(d_clock >= 20 * NS_PER_MS);
        assert!(d_clock.abs_diff(d_instant) < NS_PER_MS, "{d_clock} vs {d_instant}");
    }

    #[test]
    fn timespec_conversion() {
        assert_eq!(timespec_to_ns(0, 0), 0);
        assert_eq!(timespec_to_ns(2, 500), 2_000_000_500);
        assert_eq!(timespec_to_ns(-1, 5), 5);
        assert_eq!(timespec_to_ns(i64::MAX, 0), u64::MAX);
    }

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
