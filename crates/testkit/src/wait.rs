//! Waiting for a condition with a deadline: one loop instead of a hand-written
//! `Instant::now() + timeout` loop in every test.

use std::time::{Duration, Instant};

/// A poll interval that suits most process tests: short against a 10 ms control tick,
/// long enough not to steal a core from the processes under test.
pub const POLL: Duration = Duration::from_millis(10);

/// What a probe of [`wait_until`] reports: `bool` (seen or not) or `Option<T>` (the value
/// seen, if any).
pub trait Seen {
    /// What [`wait_until`] returns once seen: `()` for `bool`, `T` for `Option<T>`.
    type Value;
    /// `Some` once the condition holds.
    fn seen(self) -> Option<Self::Value>;
}

impl Seen for bool {
    type Value = ();
    fn seen(self) -> Option<()> {
        self.then_some(())
    }
}

impl<T> Seen for Option<T> {
    type Value = T;
    fn seen(self) -> Option<T> {
        self
    }
}

/// Probes every `poll` until `probe` sees its condition, at most `timeout` (the probe runs
/// at least once, and once more at the deadline); `None` if it never did.
pub fn try_wait_until<S: Seen>(timeout: Duration, poll: Duration, mut probe: impl FnMut() -> S) -> Option<S::Value> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(v) = probe().seen() {
            return Some(v);
        }
        let now = Instant::now();
        if now >= deadline {
            return None;
        }
        std::thread::sleep(poll.min(deadline - now));
    }
}

/// As [`try_wait_until`], but a timeout is the test's failure: panics with
/// `timed out after {timeout:?} waiting for {what}`. Returns what the probe saw.
///
/// ```
/// use std::time::Duration;
/// let mut n = 0;
/// let seen = lightseek_testkit::wait_until("n to reach 3", Duration::from_secs(1), Duration::ZERO, || {
///     n += 1;
///     (n >= 3).then_some(n)
/// });
/// assert_eq!(seen, 3);
/// ```
#[track_caller]
pub fn wait_until<S: Seen>(what: &str, timeout: Duration, poll: Duration, probe: impl FnMut() -> S) -> S::Value {
    match try_wait_until(timeout, poll, probe) {
        Some(v) => v,
        None => panic!("timed out after {timeout:?} waiting for {what}"),
    }
}

/// A point in time a loop must finish by, for loops that do more than probe (collect,
/// pump, feed) between checks.
#[derive(Debug, Clone, Copy)]
pub struct Deadline(Instant);

impl Deadline {
    /// `timeout` from now.
    pub fn after(timeout: Duration) -> Self {
        Self(Instant::now() + timeout)
    }

    /// Whether the deadline has passed.
    pub fn passed(&self) -> bool {
        Instant::now() >= self.0
    }

    /// Time left, zero once passed.
    pub fn remaining(&self) -> Duration {
        self.0.saturating_duration_since(Instant::now())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn returns_what_the_probe_saw() {
        let mut calls = 0;
        let v = wait_until("three calls", Duration::from_secs(5), Duration::from_millis(1), || {
            calls += 1;
            (calls == 3).then_some("third")
        });
        assert_eq!((v, calls), ("third", 3));
        wait_until("true", Duration::ZERO, POLL, || true);
    }

    #[test]
    fn try_gives_none_after_the_timeout_having_probed_at_the_deadline() {
        let start = Instant::now();
        let mut calls = 0;
        let v = try_wait_until(Duration::from_millis(50), Duration::from_millis(20), || {
            calls += 1;
            false
        });
        assert_eq!(v, None);
        assert!(start.elapsed() >= Duration::from_millis(50));
        assert!(calls >= 3, "{calls}");
    }

    #[test]
    #[should_panic(expected = "waiting for the port to appear")]
    fn the_panic_names_what_was_awaited() {
        wait_until("the port to appear", Duration::from_millis(10), Duration::from_millis(1), || false);
    }

    #[test]
    fn a_deadline_passes() {
        let d = Deadline::after(Duration::from_millis(20));
        assert!(!d.passed() && d.remaining() > Duration::ZERO);
        std::thread::sleep(Duration::from_millis(25));
        assert!(d.passed() && d.remaining() == Duration::ZERO);
    }
}
