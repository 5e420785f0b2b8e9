//! Stage 2 of the tick: is the light input usable? New samples are told from repeats by `seq`
//! (the daemon hands the tick every sample it has seen since the last one, and may hand the
//! newest again), and the input is stale when the newest is too old or the sensor is frozen
//! (see [`FrozenCheck`]). A stale tick feeds the estimator nothing and commands zero.

use crate::config::ValidControllerConfig;
use crate::reading::LightReading;

/// The samples of `samples` that are new: each whose `seq` differs from the one before it
/// (`last_seq` before the first). Both the bookkeeping here and the estimator's feed see the
/// tick's samples through this one definition.
pub(crate) fn fresh(
    samples: impl Iterator<Item = LightReading>,
    mut last_seq: u64,
) -> impl Iterator<Item = LightReading> {
    samples.filter(move |s| {
        let new = s.seq != last_seq;
        last_seq = s.seq;
        new
    })
}

/// What stage 2 decided for one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct InputVerdict {
    /// Command zero and feed nothing.
    pub(crate) stale: bool,
    /// Stale went on (`Some(true)`) or off (`Some(false)`) this tick.
    pub(crate) stale_changed: Option<bool>,
    /// Samples seen for the first time this tick.
    pub(crate) fresh: u64,
    /// The last `seq` before this tick: [`fresh`] from it gives this tick's new samples.
    pub(crate) seq_before: u64,
    /// Read time of the tick's newest new sample; 0 if none.
    pub(crate) t_sample_ns: u64,
}

/// Staleness across ticks: the newest sample's time, the frozen check, the last verdict.
#[derive(Debug)]
pub(crate) struct InputWatch {
    sample_timeout_ns: u64,
    frozen: FrozenCheck,
    last_seq: u64,
    last_t_ns: Option<u64>,
    stale: bool,
}

impl InputWatch {
    /// Stale until the first sample.
    pub(crate) fn new(cfg: &ValidControllerConfig) -> Self {
        InputWatch {
            sample_timeout_ns: cfg.sample_timeout_ns(),
            frozen: FrozenCheck::new(
                cfg.frozen_timeout_ns(),
                cfg.frozen_coarse_timeout_ns(),
                cfg.frozen_coarse_steps(),
            ),
            last_seq: 0,
            last_t_ns: None,
            stale: true,
        }
    }

    /// True while the input is stale (no sample yet, too old, or frozen).
    pub(crate) fn is_stale(&self) -> bool {
        self.stale
    }

    /// Takes the tick's samples (oldest first) at `now_ns`; `found` (the controller stands at
    /// the source) turns the frozen check off.
    pub(crate) fn observe(
        &mut self,
        samples: impl Iterator<Item = LightReading>,
        found: bool,
        now_ns: u64,
    ) -> InputVerdict {
        let seq_before = self.last_seq;
        let (mut n, mut t_sample_ns) = (0, 0);
        for s in fresh(samples, seq_before) {
            self.last_seq = s.seq;
            self.last_t_ns = Some(s.t_read_ns);
            n += 1;
            self.frozen.see(s.value_raw, s.t_read_ns);
            t_sample_ns = s.t_read_ns;
        }
        let frozen = self.frozen.is_frozen(found, now_ns);
        let stale = frozen || self.last_t_ns.is_none_or(|t| now_ns.saturating_sub(t) > self.sample_timeout_ns);
        let stale_changed = (stale != self.stale).then_some(stale);
        self.stale = stale;
        InputVerdict { stale, stale_changed, fresh: n, seq_before, t_sample_ns }
    }
}

/// A sensor that repeats its value bit for bit for too long is frozen (a dithering robot under
/// real light never reads exactly the same for long). A coarse reading (a few tens of the
/// sensor's smallest step: dim light) may repeat for seconds while the robot moves slowly
/// through a weak gradient, so it gets the longer timeout; a sensor that never changed has
/// shown no step and gets the short one.
#[derive(Debug)]
pub(crate) struct FrozenCheck {
    /// 0: off.
    timeout_ns: u64,
    coarse_timeout_ns: u64,
    coarse_steps: f64,
    /// The smallest change between two successive values seen: the sensor's step, if it has
    /// one (a continuous reading drives it towards zero, so it never looks coarse).
    step_seen: Option<f64>,
    /// The last value and since when it has not changed.
    unchanged_since: Option<(f64, u64)>,
}

impl FrozenCheck {
    /// `timeout_ns` 0 turns the check off.
    pub(crate) fn new(timeout_ns: u64, coarse_timeout_ns: u64, coarse_steps: f64) -> Self {
        FrozenCheck { timeout_ns, coarse_timeout_ns, coarse_steps, step_seen: None, unchanged_since: None }
    }

    /// One new sample's value, read at `t_ns`.
    pub(crate) fn see(&mut self, value: f64, t_ns: u64) {
        match self.unchanged_since {
            Some((v, _)) if v.to_bits() == value.to_bits() => {}
            previous => {
                let step = previous.map_or(f64::NAN, |(v, _)| (value - v).abs());
                if step.is_finite() && step > 0.0 {
                    self.step_seen = Some(self.step_seen.map_or(step, |q| q.min(step)));
                }
                self.unchanged_since = Some((value, t_ns));
            }
        }
    }

    /// True when the value has not changed for longer than its timeout at `now_ns`. Standing
    /// still at a found source, a quantised sensor may repeat itself bit for bit: that is
    /// not a frozen sensor (the robot commands zero either way; a stale input clears found,
    /// so a dead sensor never keeps it).
    pub(crate) fn is_frozen(&self, found: bool, now_ns: u64) -> bool {
        self.timeout_ns > 0
            && !found
            && self.unchanged_since.is_some_and(|(v, since)| {
                let coarse = self.step_seen.is_some_and(|q| v.abs() < self.coarse_steps * q);
                let timeout = if coarse { self.coarse_timeout_ns } else { self.timeout_ns };
                now_ns.saturating_sub(since) > timeout
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn reading(seq: u64, t_ms: u64, value_raw: f64) -> LightReading {
        LightReading { seq, t_read_ns: t_ms * MS, value_raw, first_after_reset: false }
    }

    /// 60 ms sample timeout, 1 s frozen, 5 s coarse below 50 steps.
    fn watch() -> InputWatch {
        InputWatch {
            sample_timeout_ns: 60 * MS,
            frozen: FrozenCheck::new(1000 * MS, 5000 * MS, 50.0),
            last_seq: 0,
            last_t_ns: None,
            stale: true,
        }
    }

    #[test]
    fn fresh_skips_each_repeat_of_the_sample_before() {
        let s = [reading(3, 0, 1.0), reading(3, 0, 1.0), reading(4, 0, 2.0), reading(4, 0, 2.0), reading(3, 0, 3.0)];
        let seqs: Vec<u64> = fresh(s.into_iter(), 0).map(|r| r.seq).collect();
        assert_eq!(seqs, [3, 4, 3]);
        let seqs: Vec<u64> = fresh(s.into_iter(), 3).map(|r| r.seq).collect();
        assert_eq!(seqs, [4, 3]);
    }

    #[test]
    fn no_sample_is_stale_a_fresh_one_is_not_and_60_ms_of_silence_is() {
        let mut w = watch();
        let v = w.observe(std::iter::empty(), false, 10 * MS);
        assert_eq!(v, InputVerdict { stale: true, stale_changed: None, fresh: 0, seq_before: 0, t_sample_ns: 0 });
        let batch = [reading(1, 15, 100.0), reading(2, 18, 101.0)];
        let v = w.observe(batch.into_iter(), false, 20 * MS);
        assert_eq!(
            v,
            InputVerdict { stale: false, stale_changed: Some(false), fresh: 2, seq_before: 0, t_sample_ns: 18 * MS }
        );
        // The newest again: nothing new, still fresh 60 ms after it, stale after that.
        let v = w.observe([reading(2, 18, 101.0)].into_iter(), false, 78 * MS);
        assert_eq!(v, InputVerdict { stale: false, stale_changed: None, fresh: 0, seq_before: 2, t_sample_ns: 0 });
        let v = w.observe([reading(2, 18, 101.0)].into_iter(), false, 78 * MS + 1);
        assert_eq!(v.stale_changed, Some(true));
        assert!(w.is_stale());
    }

    #[test]
    fn a_value_unchanged_for_over_a_second_is_frozen_unless_found() {
        let mut w = watch();
        for k in 1..=60 {
            let v = w.observe([reading(k, 20 * k, 100.0)].into_iter(), false, 20 * k * MS);
            // Unchanged since 20 ms: frozen once more than 1000 ms have passed.
            assert_eq!(v.stale, 20 * k - 20 > 1000, "{k}");
        }
        let mut f = FrozenCheck::new(1000 * MS, 5000 * MS, 50.0);
        f.see(100.0, 0);
        assert!(!f.is_frozen(false, 1000 * MS));
        assert!(f.is_frozen(false, 1000 * MS + 1));
        assert!(!f.is_frozen(true, 1000 * MS + 1));
        // A change restarts it.
        f.see(100.5, 1500 * MS);
        assert!(!f.is_frozen(false, 2500 * MS));
        assert!(f.is_frozen(false, 2500 * MS + 1));
        // Off.
        let mut off = FrozenCheck::new(0, 5000 * MS, 50.0);
        off.see(1.0, 0);
        assert!(!off.is_frozen(false, u64::MAX));
    }

    #[test]
    fn a_coarse_reading_gets_the_longer_timeout() {
        let mut f = FrozenCheck::new(1000 * MS, 5000 * MS, 50.0);
        // Steps of 4 and 8 seen: the step is 4, so below 200 is coarse.
        f.see(192.0, 0);
        f.see(200.0, 10 * MS);
        f.see(196.0, 20 * MS);
        assert_eq!(f.step_seen, Some(4.0));
        assert!(!f.is_frozen(false, 20 * MS + 5000 * MS));
        assert!(f.is_frozen(false, 20 * MS + 5000 * MS + 1));
        // 200 is not below 50 steps: the short timeout.
        f.see(200.0, 6000 * MS);
        assert!(f.is_frozen(false, 7000 * MS + 1));
        // NaN shows no step.
        f.see(f64::NAN, 8000 * MS);
        f.see(300.0, 8010 * MS);
        assert_eq!(f.step_seen, Some(4.0));
    }
}
