//! The loop's clock arithmetic without a clock: absolute deadlines one period apart, and the
//! overrun rule (whole missed periods are counted and skipped, never burst through).

/// Absolute tick deadlines and the overrun count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Schedule {
    period_ns: u64,
    deadline_ns: u64,
    overruns: u64,
}

impl Schedule {
    /// The first deadline is one period after `start_ns` (the end of the set-up, or the set-up
    /// time would count as overruns).
    pub fn new(period_ns: u64, start_ns: u64) -> Self {
        Schedule { period_ns: period_ns.max(1), deadline_ns: start_ns, overruns: 0 }
    }

    /// Advances to the next deadline and returns it: sleep until then.
    pub fn next_deadline(&mut self) -> u64 {
        self.deadline_ns += self.period_ns;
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

    /// Missed periods since the start.
    pub fn overruns(&self) -> u64 {
        self.overruns
    }

    /// The tick period.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
}
