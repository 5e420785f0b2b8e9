//! CLOCK_MONOTONIC time and absolute-deadline sleep.

/// CLOCK_MONOTONIC nanoseconds: the bus's clock, re-exported so there is one.
pub use lightseek_bus::monotonic_ns;

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns`. An absolute deadline does not
/// accumulate drift the way "sleep for the period" does. Returns at once if it has passed.
pub fn sleep_until_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; a null remainder is allowed with TIMER_ABSTIME.
        let rc =
            unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) };
        // Interrupted by a signal: sleep again towards the same absolute deadline.
        if rc != libc::EINTR {
            return;
        }
    }
}
