//! Knowing within milliseconds that the producer of an input died, without a short timeout.
//!
//! A SIGKILLed process cannot say goodbye, and iceoryx2 notices the death only when some
//! process scans the node list (`Node::try_cleanup_dead_nodes`); the scan then removes the dead
//! node's ports and sends its notifiers' "dead" event (`lightseek_bus::events::PUBLISHER_DEAD`)
//! to their listeners. So a consumer whose input comes at a rhythm scans as soon as the input
//! is overdue ([`ProducerWatch`]): a dead producer is then known one interval and a bit after
//! its last sample, while a producer that is only late (a loaded machine) costs a scan and
//! nothing else: no stop, since only a death produces the event.

use lightseek_bus::Ipc;
use lightseek_bus::iceoryx2::prelude::Node;

/// The input is overdue `interval + max(interval / SLACK_DIVISOR, min_slack)` after the last
/// arrival.
pub const SLACK_DIVISOR: u64 = 4;
/// Fruitless scans back off, doubling from half an interval up to this.
pub const MAX_SCAN_GAP_NS: u64 = 1_000_000_000;
/// Scans stay at every half interval for this long after the input became overdue.
pub const FAST_SCAN_NS: u64 = 250_000_000;
/// Intervals averaged plainly before the rhythm is trusted.
pub const LEARN_INTERVALS: u64 = 8;

/// Tracks one input's rhythm and says when to scan for dead nodes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProducerWatch {
    min_slack_ns: u64,
    last_ns: Option<u64>,
    interval_ns: Option<u64>,
    intervals: u64,
    next_scan_ns: u64,
    scan_gap_ns: u64,
    scans: u64,
    found: u64,
}

impl ProducerWatch {
    /// Nothing seen yet; `min_slack_ns` is the least lateness that triggers a scan (the
    /// producer's wake-up jitter on a loaded machine, ~2 ms).
    pub fn new(min_slack_ns: u64) -> Self {
        ProducerWatch {
            min_slack_ns,
            last_ns: None,
            interval_ns: None,
            intervals: 0,
            next_scan_ns: 0,
            scan_gap_ns: 0,
            scans: 0,
            found: 0,
        }
    }

    /// An input arrived at `now_ns`: learns the rhythm (an average over ~8 intervals; a gap
    /// longer than 4 intervals is an outage, not the rhythm) and resets the back-off.
    pub fn arrived(&mut self, now_ns: u64) {
        if let Some(last) = self.last_ns
            && now_ns > last
        {
            let gap = now_ns - last;
            self.intervals = self.intervals.saturating_add(1);
            self.interval_ns = Some(match self.interval_ns {
                None => gap,
                // The first intervals are averaged as they come (a start-up burst must not
                // become the rhythm); after that a gap of 4 intervals is an outage.
                Some(i) if self.intervals <= LEARN_INTERVALS => {
                    let n = self.intervals;
                    (i * (n - 1) + gap) / n
                }
                Some(i) if gap > i.saturating_mul(4) => i,
                Some(i) => i - i / 8 + gap / 8,
            });
        }
        self.last_ns = Some(now_ns);
        self.scan_gap_ns = 0;
        self.next_scan_ns = 0;
    }

    /// The rhythm learnt so far, once [`LEARN_INTERVALS`] intervals were seen.
    pub fn interval_ns(&self) -> Option<u64> {
        self.rhythm_ns()
    }

    fn rhythm_ns(&self) -> Option<u64> {
        self.interval_ns.filter(|_| self.intervals >= LEARN_INTERVALS)
    }

    /// When the next scan is due (the input is overdue and the back-off has passed); `None`
    /// before the rhythm is known.
    pub fn scan_at_ns(&self) -> Option<u64> {
        self.rhythm_ns()?;
        Some(self.overdue_at_ns().max(self.next_scan_ns))
    }

    /// When the input became (or becomes) overdue; `u64::MAX` before the rhythm is known.
    fn overdue_at_ns(&self) -> u64 {
        match (self.last_ns, self.rhythm_ns()) {
            (Some(last), Some(interval)) => {
                last.saturating_add(interval).saturating_add((interval / SLACK_DIVISOR).max(self.min_slack_ns))
            }
            _ => u64::MAX,
        }
    }

    /// True if a scan is due at `now_ns`.
    pub fn scan_due(&self, now_ns: u64) -> bool {
        self.scan_at_ns().is_some_and(|t| now_ns >= t)
    }

    /// Records a scan at `now_ns` that cleaned up `dead` nodes, and backs off: every half
    /// interval for the first [`FAST_SCAN_NS`] (a SIGKILLed process on a loaded machine may
    /// take tens of ms to exit and free its node), then doubling.
    pub fn scanned(&mut self, now_ns: u64, dead: u64) {
        let half = (self.interval_ns.unwrap_or(self.min_slack_ns) / 2).max(1);
        let overdue_for = now_ns.saturating_sub(self.overdue_at_ns());
        self.scan_gap_ns =
            if self.scan_gap_ns == 0 || overdue_for < FAST_SCAN_NS { half } else { self.scan_gap_ns.saturating_mul(2) }
                .min(MAX_SCAN_GAP_NS);
        self.next_scan_ns = now_ns.saturating_add(self.scan_gap_ns);
        self.scans += 1;
        self.found += dead;
    }

    /// Scans when due: asks iceoryx2 to clean up every dead node (our listener then gets
    /// the dead publisher's event). Returns how many dead nodes were cleaned up, `None` if no
    /// scan was due.
    pub fn scan_if_due(&mut self, node: &Node<Ipc>, now_ns: u64) -> Option<u64> {
        if !self.scan_due(now_ns) {
            return None;
        }
        let dead = node.try_cleanup_dead_nodes().cleanups;
        self.scanned(now_ns, dead);
        Some(dead)
    }

    /// Scans so far.
    pub fn scans(&self) -> u64 {
        self.scans
    }

    /// Dead nodes cleaned up by this watch's scans.
    pub fn found(&self) -> u64 {
        self.found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn a_rhythmic_input_is_overdue_a_quarter_interval_late_and_scans_back_off() {
        let mut w = ProducerWatch::new(2 * MS);
        assert_eq!(w.scan_at_ns(), None, "no rhythm yet");
        for k in 0..10 {
            w.arrived(k * 20 * MS);
        }
        assert_eq!(w.interval_ns(), Some(20 * MS));
        // Last at 180 ms: overdue at 180 + 20 + 5.
        assert_eq!(w.scan_at_ns(), Some(205 * MS));
        assert!(!w.scan_due(204 * MS));
        assert!(w.scan_due(205 * MS));
        w.scanned(205 * MS, 0);
        assert_eq!(w.scan_at_ns(), Some(215 * MS), "then every half interval");
        w.scanned(215 * MS, 0);
        assert_eq!(w.scan_at_ns(), Some(225 * MS), "for the first 250 ms");
        w.scanned(460 * MS, 0);
        assert_eq!(w.scan_at_ns(), Some(480 * MS), "then doubling");
        for _ in 0..20 {
            w.scanned(600 * MS, 0);
        }
        assert_eq!(w.scan_at_ns(), Some(600 * MS + MAX_SCAN_GAP_NS));
        assert_eq!(w.scans(), 23);
        // An arrival resets it.
        w.arrived(2_000 * MS);
        assert_eq!(w.scan_at_ns(), Some(2_025 * MS));
    }

    #[test]
    fn the_slack_is_at_least_the_minimum_and_an_outage_does_not_teach_the_rhythm() {
        let mut w = ProducerWatch::new(2 * MS);
        // A start-up burst (two inputs 10 us apart) is averaged in, not learnt as the rhythm.
        w.arrived(0);
        w.arrived(10_000);
        for k in 1..7 {
            w.arrived(k * 4 * MS);
        }
        assert_eq!(w.scan_at_ns(), None, "seven intervals: still learning");
        w.arrived(28 * MS);
        let learnt = w.interval_ns().unwrap();
        assert!(learnt.abs_diff(28 * MS / 8) < 10, "{learnt}: the mean of the eight intervals");
        assert_eq!(w.scan_at_ns(), Some(28 * MS + learnt + 2 * MS));
        w.arrived(500 * MS);
        assert_eq!(w.interval_ns(), Some(learnt), "an outage is not the rhythm");
        w.arrived(504 * MS + MS);
        assert_eq!(w.interval_ns(), Some(learnt - learnt / 8 + 5 * MS / 8));
    }
}
