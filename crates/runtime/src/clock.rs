//! CLOCK_MONOTONIC time and absolute-deadline sleep: the one clock every process stamps the
//! bus with (`lightseek_msg::time` says what a stamp means). `std::time::Instant` reads the
//! same clock on Linux but does not expose the raw value, so this calls `clock_gettime`
//! (rustix, through the vDSO as libc would).

use lightseek_msg::time::NS_PER_SEC;
use rustix::io::Errno;
use rustix::thread::{ClockId, clock_nanosleep_absolute};
use rustix::time::{DynamicClockId, Timespec, clock_gettime_dynamic};

/// Current CLOCK_MONOTONIC time in nanoseconds.
///
/// Returns 0 (the bus' "no timestamp" value) only if the kernel rejects the call, which
/// `clock_gettime` documents only for an invalid clock id or pointer, neither possible here.
pub fn monotonic_ns() -> u64 {
    // The fallible form: rustix's `clock_gettime` panics where the kernel refuses.
    match clock_gettime_dynamic(DynamicClockId::Known(rustix::time::ClockId::Monotonic)) {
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

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns`. An absolute deadline does not
/// accumulate drift the way "sleep for the period" does. Returns at once if it has passed.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = Timespec {
        tv_sec: i64::try_from(deadline_ns / 1_000_000_000).unwrap_or(i64::MAX),
        tv_nsec: i64::try_from(deadline_ns % 1_000_000_000).unwrap_or(0),
    };
    // Interrupted by a signal: sleep again towards the same absolute deadline.
    while clock_nanosleep_absolute(ClockId::Monotonic, &ts) == Err(Errno::INTR) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_msg::time::{NS_PER_MS, elapsed_ns};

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
}
