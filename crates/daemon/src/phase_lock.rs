//! Locks the tick grid's phase to the light samples' arrival, so a sample is used right after
//! it is read instead of up to one period later. The period never changes: the lock only
//! moves the grid by bounded steps, while samples keep a rhythm the grid can follow (one
//! sample every whole number of periods). Otherwise (no samples, samples faster than the
//! loop, or a period that is not a whole number of ticks) the grid free-runs where it is.
//!
//! How (docs/benchmarks.md, "The phase-locked tick"): each sample's read stamp is taken
//! relative to the nearest grid point (`offset`, in `[-P/2, P/2)`). The grid should sit just
//! after nearly all arrivals of the rhythm's cluster: at the window's [`QUANTILE`] of the
//! offsets within [`CLUSTER_DIVISOR`] of their median, plus [`LEAD_NS`]. Each tick the grid
//! moves a [`GAIN`] fraction of the way there, at most [`MAX_STEP_DIVISOR`]-th of a period,
//! and the stored offsets move with it. A sample of the rhythm that is late for its tick is
//! waited for, at most [`LATE_WAIT_DIVISOR`]-th of a period ([`PhaseLock::late_wait_until`]),
//! instead of a whole period: the grid and its period stay where they are, only that tick
//! starts later. Pure: no clock, no allocation.

/// Arrivals remembered (about 5 s at 50 Hz): enough for [`QUANTILE`] to be a rank below the
/// window's largest.
pub const WINDOW: usize = 256;
/// The grid goes after this fraction of the cluster's arrivals. The later ones are waited for
/// by their tick ([`LATE_WAIT_DIVISOR`]): the lower the point, the younger the typical sample
/// and the more ticks start late (by at most the late wait).
pub const QUANTILE: f64 = 0.95;
/// A tick whose sample is due but not there waits for it at most `period / LATE_WAIT_DIVISOR`
/// (1.25 ms at 100 Hz) past its deadline; a sample later still waits for the next tick. The
/// bus contract's bound (docs/bus.md, `WheelCommand`).
pub const LATE_WAIT_DIVISOR: u64 = lightseek_bus::time::LATE_TICK_DIVISOR;
/// Arrivals later than the median by more than `period / CLUSTER_DIVISOR` are the machine's
/// preemption outliers, not the rhythm: the grid does not chase them (they wait a period).
pub const CLUSTER_DIVISOR: u64 = 8;
/// How far after that arrival the deadline sits: the sample must be on the bus (publish
/// takes ~10 us after the read stamp) before the tick drains it, and the tick's own wake-up
/// (~50-100 us) comes on top.
pub const LEAD_NS: i64 = 100_000;
/// Fraction of the remaining phase error corrected per tick.
pub const GAIN: f64 = 0.25;
/// A step is at most `period / MAX_STEP_DIVISOR` (625 us at 100 Hz): acquisition from the
/// worst phase (half a period) takes ~10 ticks, and once locked the steps are microseconds.
pub const MAX_STEP_DIVISOR: u64 = 16;
/// An interval counts as "a whole number of periods" within `period / INTERVAL_TOLERANCE_DIVISOR`.
pub const INTERVAL_TOLERANCE_DIVISOR: u64 = 8;
/// Consecutive whole-period intervals before the lock engages.
pub const LOCK_AFTER: u32 = 4;
/// Consecutive other intervals before it lets go.
pub const UNLOCK_AFTER: u32 = 3;
/// No sample for this many expected intervals: the samples stopped; free-run.
pub const STALE_INTERVALS: u64 = 4;
/// Arrivals spread wider than `period / MAX_SPREAD_DIVISOR` (between the window's 5 % and
/// 95 % points) are no rhythm to lock to: hold the phase.
pub const MAX_SPREAD_DIVISOR: u64 = 3;
/// The spread is judged between these two points of the window.
const SPREAD_QUANTILE: f64 = 0.95;

/// The phase lock's state; [`crate::Schedule`] owns one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhaseLock {
    period_ns: u64,
    /// Arrival minus nearest grid point, re-referenced to the current grid, ring buffer.
    offsets: [i64; WINDOW],
    len: usize,
    head: usize,
    last_read_ns: Option<u64>,
    /// The last whole-period interval seen, in periods (1 = every tick).
    periods_per_sample: u64,
    good_run: u32,
    bad_run: u32,
    locked: bool,
    steps: u64,
}

impl PhaseLock {
    /// Free-running, nothing observed.
    pub fn new(period_ns: u64) -> Self {
        PhaseLock {
            period_ns: period_ns.max(1),
            offsets: [0; WINDOW],
            len: 0,
            head: 0,
            last_read_ns: None,
            periods_per_sample: 0,
            good_run: 0,
            bad_run: 0,
            locked: false,
            steps: 0,
        }
    }

    /// True while the grid follows the samples.
    pub fn is_locked(&self) -> bool {
        self.locked
    }

    /// Non-zero phase steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The sample interval the lock saw last, when it was a whole number of periods.
    pub fn sample_interval_ns(&self) -> Option<u64> {
        (self.periods_per_sample > 0).then(|| self.periods_per_sample * self.period_ns)
    }

    /// While locked, when the rhythm's next sample is due by the tick of `deadline_ns` (the
    /// newest observed came a whole interval before, give or take half a period) and has not
    /// come: the latest time that tick may wait for it. `None` otherwise (free-running, or this
    /// tick's sample is already in).
    pub fn late_wait_until(&self, deadline_ns: u64) -> Option<u64> {
        let (interval, last) = (self.sample_interval_ns()?, self.last_read_ns?);
        if !self.locked {
            return None;
        }
        let half = self.period_ns / 2;
        let expected = last.saturating_add(interval);
        let wait_ns = self.period_ns / LATE_WAIT_DIVISOR;
        // A sample read within half a period before this deadline is this tick's own.
        let due = last.saturating_add(half) < deadline_ns && expected <= deadline_ns.saturating_add(half);
        due.then(|| deadline_ns.saturating_add(wait_ns))
    }

    /// Read stamp of the newest sample observed.
    pub fn last_read_ns(&self) -> Option<u64> {
        self.last_read_ns
    }

    /// A sample read at `t_read_ns`, seen by the tick whose deadline (grid point) is
    /// `deadline_ns`. Older or repeated stamps are ignored.
    pub fn observe(&mut self, t_read_ns: u64, deadline_ns: u64) {
        if self.last_read_ns.is_some_and(|last| t_read_ns <= last) {
            return;
        }
        let p = self.period_ns as i128;
        if let Some(last) = self.last_read_ns {
            let interval = t_read_ns - last;
            let n = (interval + self.period_ns / 2) / self.period_ns;
            let off_grid = interval.abs_diff(n * self.period_ns);
            if n >= 1 && off_grid <= self.period_ns / INTERVAL_TOLERANCE_DIVISOR {
                self.periods_per_sample = n;
                self.good_run = self.good_run.saturating_add(1);
                self.bad_run = 0;
            } else {
                self.bad_run = self.bad_run.saturating_add(1);
                self.good_run = 0;
            }
        }
        self.last_read_ns = Some(t_read_ns);
        // Offset from the nearest grid point, in [-P/2, P/2).
        let d = t_read_ns as i128 - deadline_ns as i128;
        let offset = (d + p / 2).rem_euclid(p) - p / 2;
        self.offsets[self.head] = offset as i64;
        self.head = (self.head + 1) % WINDOW;
        self.len = (self.len + 1).min(WINDOW);
        if self.bad_run >= UNLOCK_AFTER {
            self.release();
        } else if !self.locked && self.good_run >= LOCK_AFTER {
            self.locked = true;
        }
    }

    /// The phase step for the next deadline at `next_deadline_ns` (positive: later), already
    /// taken into the stored offsets. Zero while free-running.
    pub fn step(&mut self, next_deadline_ns: u64) -> i64 {
        let stale_after = self.sample_interval_ns().map_or(u64::MAX, |i| i.saturating_mul(STALE_INTERVALS));
        if self.last_read_ns.is_some_and(|last| next_deadline_ns.saturating_sub(last) > stale_after) {
            self.release();
        }
        if !self.locked || self.len == 0 {
            return 0;
        }
        // The arrivals as offsets in [-P/2, P/2), and in [0, P) for a cluster that straddles
        // half a period (it would look split in two): whichever is tighter.
        let p = self.period_ns as i64;
        let mut centred = [0_i64; WINDOW];
        let mut shifted = [0_i64; WINDOW];
        self.sorted(&mut centred, |o| (o + p / 2).rem_euclid(p) - p / 2);
        self.sorted(&mut shifted, |o| o.rem_euclid(p));
        let n = self.len;
        let spread = |w: &[i64]| rank(w, SPREAD_QUANTILE) - rank(w, 1.0 - SPREAD_QUANTILE);
        let window = if spread(&shifted[..n]) < spread(&centred[..n]) { &shifted[..n] } else { &centred[..n] };
        if spread(window) > (self.period_ns / MAX_SPREAD_DIVISOR) as i64 {
            return 0;
        }
        // The cluster: the sorted window up to its median plus the outlier bound.
        let bound = window[n / 2].saturating_add((self.period_ns / CLUSTER_DIVISOR) as i64);
        let cluster = &window[..window.partition_point(|o| *o <= bound)];
        let hi = rank(cluster, QUANTILE);
        // Grid points repeat every period: the shortest way there.
        let error = (hi + LEAD_NS + p / 2).rem_euclid(p) - p / 2;
        let max_step = (self.period_ns / MAX_STEP_DIVISOR).max(1) as i64;
        let step = ((error as f64 * GAIN) as i64).clamp(-max_step, max_step);
        if step != 0 {
            self.steps += 1;
            for o in &mut self.offsets[..self.len] {
                *o -= step;
            }
        }
        step
    }

    /// The remembered offsets mapped by `wrap`, sorted, into `out[..len]`.
    fn sorted(&self, out: &mut [i64; WINDOW], wrap: impl Fn(i64) -> i64) {
        let window = &mut out[..self.len];
        for (w, o) in window.iter_mut().zip(&self.offsets[..self.len]) {
            *w = wrap(*o);
        }
        window.sort_unstable();
    }

    /// Back to free running, forgetting the arrivals (a new lock starts from fresh ones).
    fn release(&mut self) {
        self.locked = false;
        self.len = 0;
        self.head = 0;
        self.good_run = 0;
        self.bad_run = 0;
    }
}

/// The `q` point of a sorted, non-empty window (nearest rank).
fn rank(sorted: &[i64], q: f64) -> i64 {
    let n = sorted.len();
    sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: u64 = 10_000_000;

    /// Runs a grid starting at 0 against samples `first + k * interval` (plus `jitter(k)`),
    /// returning the deadlines.
    fn run(ticks: u64, first: u64, interval: u64, jitter: impl Fn(u64) -> u64) -> (PhaseLock, Vec<u64>) {
        let mut lock = PhaseLock::new(P);
        let mut deadline = 0_u64;
        let mut next_sample = 0_u64;
        let mut deadlines = Vec::new();
        for _ in 0..ticks {
            let step = lock.step(deadline + P);
            deadline = (deadline as i64 + P as i64 + step) as u64;
            deadlines.push(deadline);
            while first + next_sample * interval + jitter(next_sample) <= deadline {
                lock.observe(first + next_sample * interval + jitter(next_sample), deadline);
                next_sample += 1;
            }
        }
        (lock, deadlines)
    }

    /// For samples `first + k * interval + jitter(k)`, `k` in `ks`, read at or after
    /// `deadlines[from]`: each `k` and how long its sample waited for its tick (none when it
    /// came within the late wait after a deadline: that tick waited for it).
    fn waits(
        deadlines: &[u64],
        from: usize,
        ks: std::ops::Range<u64>,
        (first, interval): (u64, u64),
        jitter: impl Fn(u64) -> u64,
    ) -> Vec<(u64, u64)> {
        ks.filter_map(|k| {
            let t = first + k * interval + jitter(k);
            let next = deadlines.iter().position(|d| *d >= t).unwrap();
            let waited = next > 0 && t - deadlines[next - 1] <= P / LATE_WAIT_DIVISOR;
            (t >= deadlines[from]).then(|| (k, if waited { 0 } else { deadlines[next] - t }))
        })
        .collect()
    }

    #[test]
    fn locks_a_50_hz_sensor_to_just_after_its_arrival() {
        // Samples every 20 ms, 3.7 ms after the grid's phase.
        let (lock, deadlines) = run(200, 3_700_000, 20_000_000, |_| 0);
        assert!(lock.is_locked());
        let last = *deadlines.last().unwrap();
        let arrival_phase = (last - 3_700_000) % 20_000_000;
        let after_ns = arrival_phase.min(arrival_phase.abs_diff(10_000_000));
        assert!(after_ns.abs_diff(LEAD_NS as u64) < 5_000, "deadline {after_ns} ns after the arrival");
        // The period stays P, steps bounded by P/16.
        for w in deadlines.windows(2) {
            assert!((w[1] - w[0]).abs_diff(P) <= P / MAX_STEP_DIVISOR, "{}", w[1] - w[0]);
        }
        let settled: Vec<u64> = deadlines[100..].windows(2).map(|w| w[1] - w[0]).collect();
        assert!(settled.iter().all(|d| d.abs_diff(P) <= 1_000), "locked periods within 1 us of P");
    }

    #[test]
    fn a_jittered_sensor_stays_ahead_of_the_tick_for_most_samples() {
        // Arrivals scatter over 300 us (a pseudo-random pattern) plus a rare 3 ms outlier.
        let jitter = |k: u64| if k % 97 == 50 { 3_000_000 } else { (k * 7919 % 31) * 10_000 };
        let (lock, deadlines) = run(1000, 1_000_000, 20_000_000, jitter);
        assert!(lock.is_locked());
        // From tick 100 on, count samples whose next deadline is more than 1 ms after them.
        let waits = waits(&deadlines, 100, 10..490, (1_000_000, 20_000_000), jitter);
        let total = waits.len();
        let late = waits.iter().filter(|(_, w)| *w > 1_000_000).count();
        assert!(total > 300);
        assert!(late * 100 <= total * 2, "{late} of {total} samples waited more than 1 ms");
    }

    #[test]
    fn the_whole_cluster_comes_before_its_tick_and_only_outliers_wait_a_period() {
        // Arrivals scatter over 600 us, and 1 in 97 is a 3 ms preemption outlier: every
        // sample of the cluster is used within 1 ms, so late ones are just the outliers.
        let outlier = |k: u64| k % 97 == 50;
        let jitter = |k: u64| if outlier(k) { 3_000_000 } else { (k * 7919 % 61) * 10_000 };
        let (lock, deadlines) = run(2000, 1_000_000, 20_000_000, jitter);
        assert!(lock.is_locked());
        let waits = waits(&deadlines, 600, 0..990, (1_000_000, 20_000_000), jitter);
        let total = waits.len();
        let (late_outliers, late_cluster): (Vec<u64>, Vec<u64>) =
            waits.iter().filter(|(_, w)| *w > 1_000_000).map(|(k, _)| *k).partition(|k| outlier(*k));
        let (late_outliers, late_cluster) = (late_outliers.len(), late_cluster.len());
        assert!(total > 600);
        assert_eq!(late_cluster, 0, "{late_cluster} of {total} cluster samples waited more than 1 ms");
        assert!(late_outliers * 97 <= total + 97, "{late_outliers} outliers late of {total}");
    }

    #[test]
    fn free_runs_when_samples_are_faster_than_the_loop_or_not_a_whole_number_of_periods() {
        for interval in [5_000_000, 15_000_000, 33_333_333] {
            let (lock, deadlines) = run(300, 2_000_000, interval, |_| 0);
            assert!(!lock.is_locked(), "interval {interval}");
            assert!(deadlines.windows(2).all(|w| w[1] - w[0] == P), "interval {interval}: untouched grid");
        }
    }

    #[test]
    fn lets_go_when_samples_stop_and_locks_again_when_they_return() {
        let mut lock = PhaseLock::new(P);
        for k in 0..10_u64 {
            lock.observe(3_000_000 + k * 20_000_000, k * 20_000_000 + 10_000_000);
        }
        assert!(lock.is_locked());
        assert_eq!(lock.sample_interval_ns(), Some(20_000_000));
        // 100 ms later with nothing new: free-running, no step.
        assert_eq!(lock.step(300_000_000), 0);
        assert!(!lock.is_locked());
        for k in 0..5_u64 {
            lock.observe(400_000_000 + k * 20_000_000, 410_000_000 + k * 20_000_000);
        }
        assert!(lock.is_locked());
        assert_ne!(lock.step(500_000_000), 0);
    }

    #[test]
    fn locks_from_the_worst_phase_half_a_period_away() {
        // Arrivals jitter around +-P/2, where the nearest grid point flips from one to the next.
        let jitter = |k: u64| (k * 7919 % 11) * 20_000;
        let (lock, deadlines) = run(300, 4_900_000, 20_000_000, jitter);
        assert!(lock.is_locked());
        let last = *deadlines.last().unwrap();
        let phase = (last + 20_000_000 - 4_900_000) % 10_000_000;
        assert!(phase > 100_000 && phase < 500_000, "deadline {phase} ns after the earliest arrival");
    }

    #[test]
    fn a_late_sample_is_waited_for_a_bounded_time_and_only_when_due() {
        let mut lock = PhaseLock::new(P);
        // 50 Hz, read 0.3 ms before every other deadline.
        for k in 0..10_u64 {
            lock.observe(k * 20_000_000 + 9_700_000, k * 20_000_000 + 10_000_000);
        }
        assert!(lock.is_locked());
        let last_tick = 9 * 20_000_000 + 10_000_000;
        // The tick that took the sample, and the one after it (none due): no wait.
        assert_eq!(lock.late_wait_until(last_tick), None);
        assert_eq!(lock.late_wait_until(last_tick + P), None);
        // The next sample's tick: wait at most P / LATE_WAIT_DIVISOR past its deadline.
        let due_tick = last_tick + 2 * P;
        assert_eq!(lock.late_wait_until(due_tick), Some(due_tick + P / LATE_WAIT_DIVISOR));
        // Free-running: never wait.
        assert_eq!(PhaseLock::new(P).late_wait_until(due_tick), None);
    }

    #[test]
    fn repeated_or_older_stamps_are_ignored() {
        let mut lock = PhaseLock::new(P);
        lock.observe(50_000_000, 50_000_000);
        let before = lock.clone();
        lock.observe(50_000_000, 60_000_000);
        lock.observe(40_000_000, 60_000_000);
        assert_eq!(lock, before);
    }
}
