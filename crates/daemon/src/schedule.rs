//! The loop's clock arithmetic without a clock: absolute deadlines one period apart, the
//! overrun rule (whole missed periods are counted and skipped, never burst through), and the
//! grid's phase lock to the light samples ([`PhaseLock`]: bounded steps, the period itself
//! never changes).

use crate::phase_lock::PhaseLock;

/// Absolute tick deadlines, the overrun count and the phase lock.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schedule {
    period_ns: u64,
    deadline_ns: u64,
    overruns: u64,
    lock: PhaseLock,
}

impl Schedule {
    /// The first deadline is one period after `start_ns` (the end of the set-up, or the set-up
    /// time would count as overruns).
    pub fn new(period_ns: u64, start_ns: u64) -> Self {
        let period_ns = period_ns.max(1);
        Schedule { period_ns, deadline_ns: start_ns, overruns: 0, lock: PhaseLock::new(period_ns) }
    }

    /// Advances to the next deadline and returns it: sleep until then. While locked, the
    /// deadline is one period plus the lock's bounded phase step after the last.
    pub fn next_deadline(&mut self) -> u64 {
        let nominal = self.deadline_ns + self.period_ns;
        let step = self.lock.step(nominal);
        self.deadline_ns = nominal.saturating_add_signed(step);
        self.deadline_ns
    }

    /// The loop woke at `now_ns` for the current deadline. When whole periods were missed,
    /// counts each as an overrun and restarts the schedule from now; returns how many.
    pub fn woke(&mut self, now_ns: u64) -> u64 {
        if now_ns < self.deadline_ns + self.period_ns {
            return 0;
        }
        let missed = (now_ns - self.deadline_ns) / self.period_ns;
        self.overruns += missed;
        self.deadline_ns += missed * self.period_ns;
        missed
    }

    /// A light sample read at `t_read_ns` was taken by the current tick: the phase lock
    /// learns its arrival.
    pub fn sample(&mut self, t_read_ns: u64) {
        self.lock.observe(t_read_ns, self.deadline_ns);
    }

    /// When the current tick's sample is due but not in: the latest time to wait for it
    /// ([`PhaseLock::late_wait_until`]).
    pub fn late_wait_until(&self) -> Option<u64> {
        self.lock.late_wait_until(self.deadline_ns)
    }

    /// The phase lock (locked or free-running, the sample interval it saw).
    pub fn phase_lock(&self) -> &PhaseLock {
        &self.lock
    }

    /// The current deadline (the grid point of the tick in progress).
    pub fn deadline_ns(&self) -> u64 {
        self.deadline_ns
    }

    /// Missed periods since the start.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// The tick period.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
}
