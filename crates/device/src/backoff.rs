//! Exponential reconnect backoff: a lost device is retried quickly at first (USB
//! re-enumeration takes a fraction of a second) and then less often, so a missing device
//! does not keep a core busy. The schedule runs on the caller's clock: every method that
//! needs the time is handed it.

/// When the next reconnect attempt is due: after a failure at `now_ns`, `first_ns` later,
/// then `2·first_ns`, `4·first_ns`, ... capped at `max_ns`, until [`reset`](Self::reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Backoff {
    first_ns: u64,
    max_ns: u64,
    delay_ns: u64,
    next_attempt_ns: u64,
}

impl Backoff {
    /// Delays from `first_ns` to `max_ns`; the first attempt is due at once. `first_ns` is
    /// raised to at least 1 and `max_ns` to at least `first_ns`, so the schedule is always
    /// well defined (config layers reject such values earlier).
    #[must_use]
    pub const fn new(first_ns: u64, max_ns: u64) -> Self {
        let first_ns = if first_ns == 0 { 1 } else { first_ns };
        let max_ns = if max_ns < first_ns { first_ns } else { max_ns };
        Self { first_ns, max_ns, delay_ns: first_ns, next_attempt_ns: 0 }
    }

    /// The same from milliseconds (a config's `reconnect_min_ms`, `reconnect_max_ms`); a
    /// first delay of 0 ms is raised to 1 ms.
    #[must_use]
    pub const fn from_ms(first_ms: u64, max_ms: u64) -> Self {
        let first_ms = if first_ms == 0 { 1 } else { first_ms };
        Self::new(first_ms.saturating_mul(1_000_000), max_ms.saturating_mul(1_000_000))
    }

    /// An attempt failed (or the device was lost) at `now_ns`: the next is due one delay
    /// later, and the delay after it doubles, up to the cap. Returns when the next is due.
    pub fn failed(&mut self, now_ns: u64) -> u64 {
        self.next_attempt_ns = now_ns.saturating_add(self.delay_ns);
        self.delay_ns = self.delay_ns.saturating_mul(2).min(self.max_ns);
        self.next_attempt_ns
    }

    /// True if an attempt is due at `now_ns`.
    #[must_use]
    pub fn is_due(&self, now_ns: u64) -> bool {
        now_ns >= self.next_attempt_ns
    }

    /// When the next attempt is due (0 after [`reset`](Self::reset): at once).
    #[must_use]
    pub fn next_attempt_ns(&self) -> u64 {
        self.next_attempt_ns
    }

    /// The device works again: the next attempt is due at once, and the next failure waits
    /// the first delay again.
    pub fn reset(&mut self) {
        self.delay_ns = self.first_ns;
        self.next_attempt_ns = 0;
    }

    /// The first delay.
    #[must_use]
    pub fn first_ns(&self) -> u64 {
        self.first_ns
    }

    /// The longest delay.
    #[must_use]
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// The attempt times after `n` failures, each at the time its attempt was due.
    fn attempts(b: &mut Backoff, start_ns: u64, n: usize) -> Vec<u64> {
        let mut at = start_ns;
        (0..n)
            .map(|_| {
                at = b.failed(at);
                at / MS
            })
            .collect()
    }

    #[test]
    fn the_first_attempt_is_due_at_once_and_each_failure_doubles_the_wait_up_to_the_cap() {
        let mut b = Backoff::new(100 * MS, 2_000 * MS);
        assert!(b.is_due(0));
        // The motor-bridge's schedule: 100 ms, 200, 400, 800, 1600, then 2 s each.
        assert_eq!(attempts(&mut b, 1_040 * MS, 9), [1_140, 1_340, 1_740, 2_540, 4_140, 6_140, 8_140, 10_140, 12_140]);
        assert!(!b.is_due(12_139 * MS));
        assert!(b.is_due(12_140 * MS));
        assert_eq!(b.next_attempt_ns(), 12_140 * MS);
    }

    #[test]
    fn the_light_ports_default_schedule_caps_at_500_ms() {
        let mut b = Backoff::from_ms(100, 500);
        assert_eq!((b.first_ns(), b.max_ns()), (100 * MS, 500 * MS));
        assert_eq!(attempts(&mut b, 0, 6), [100, 300, 700, 1_200, 1_700, 2_200]);
    }

    #[test]
    fn reset_makes_an_attempt_due_at_once_and_starts_the_delays_over() {
        let mut b = Backoff::from_ms(50, 300);
        assert_eq!(attempts(&mut b, 0, 3), [50, 150, 350]);
        b.reset();
        assert!(b.is_due(0));
        assert_eq!(b.next_attempt_ns(), 0);
        assert_eq!(attempts(&mut b, 1_000 * MS, 4), [1_050, 1_150, 1_350, 1_650]);
    }

    #[test]
    fn degenerate_bounds_are_made_sane() {
        let mut zero = Backoff::new(0, 0);
        assert_eq!((zero.first_ns(), zero.max_ns()), (1, 1));
        assert_eq!([zero.failed(0), zero.failed(1)], [1, 2]);
        assert_eq!(Backoff::from_ms(0, 0).first_ns(), MS);
        let mut inverted = Backoff::from_ms(500, 100);
        assert_eq!(inverted.max_ns(), 500 * MS);
        assert_eq!([inverted.failed(0), inverted.failed(500 * MS)], [500 * MS, 1_000 * MS]);
    }

    #[test]
    fn huge_delays_and_times_never_overflow() {
        let mut b = Backoff::new(u64::MAX / 2 + 1, u64::MAX);
        assert_eq!(b.failed(0), u64::MAX / 2 + 1);
        assert_eq!(b.failed(0), u64::MAX);
        assert_eq!(b.failed(u64::MAX), u64::MAX);
        assert_eq!(Backoff::from_ms(u64::MAX, u64::MAX).first_ns(), u64::MAX);
    }
}
