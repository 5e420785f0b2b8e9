//! CLOCK_MONOTONIC time and absolute-deadline sleep.

use rustix::io::Errno;
use rustix::thread::{ClockId, clock_nanosleep_absolute};
use rustix::time::Timespec;

/// CLOCK_MONOTONIC nanoseconds: the bus's clock, re-exported so there is one.
pub use lightseek_bus::monotonic_ns;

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
