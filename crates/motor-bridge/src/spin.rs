//! Being awake just before the daemon's next command is due, so it is polled for instead of
//! waited for (a cross-process wake-up is the command hop's floor, ~50-150 us): how early to
//! wake is learnt from how late this process' own timed waits return, which is the
//! machine's (a VM under the normal scheduler wakes ~140 us late, SCHED_FIFO ~45 us).

/// Never wake less than this before the command.
pub const MIN_LEAD_NS: u64 = 100_000;
/// Never more: with [`SPIN_AFTER_NS`] this bounds the polling per command (12.5 % of a core
/// at 100 Hz in the worst case; ~3 % on a machine that wakes on time).
pub const MAX_LEAD_NS: u64 = 1_000_000;
/// Lead on top of the lateness learnt.
pub const MARGIN_NS: u64 = 50_000;
/// Polling gives up this long after the command was due (a late daemon: the ordinary event
/// wake-up takes over).
pub const SPIN_AFTER_NS: u64 = 250_000;
/// The lateness estimate follows each new peak at once and forgets it by 1/16 per wait.
const DECAY_DIVISOR: u64 = 16;

/// The learnt wake-up lateness of timed waits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SpinLead {
    late_ns: u64,
}

impl Default for SpinLead {
    fn default() -> Self {
        SpinLead { late_ns: MIN_LEAD_NS - MARGIN_NS }
    }
}

impl SpinLead {
    /// A wait for `until_ns` timed out (no event) and returned at `now_ns`.
    pub fn woke(&mut self, until_ns: u64, now_ns: u64) {
        let late = now_ns.saturating_sub(until_ns).min(MAX_LEAD_NS);
        self.late_ns = late.max(self.late_ns - self.late_ns / DECAY_DIVISOR);
    }

    /// How long before the command to wake.
    pub fn lead_ns(&self) -> u64 {
        (self.late_ns + MARGIN_NS).clamp(MIN_LEAD_NS, MAX_LEAD_NS)
    }
}

/// When the daemon's next command is due, on its tick grid. A command that comes late once (a
/// tick that waited for a late light sample, a preempted daemon) leaves the grid where it was:
/// following it would start the next poll after the next, on-time, command. Two late in a
/// row move it (the daemon's phase lock stepped its grid).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandGrid {
    due_ns: Option<u64>,
    late: bool,
}

impl CommandGrid {
    /// A command published at `t_ns`, with the daemon's rhythm (`None` until it is learnt).
    pub fn published(&mut self, t_ns: u64, interval_ns: Option<u64>) {
        let Some(interval) = interval_ns.filter(|i| *i > 0) else {
            *self = CommandGrid::default();
            return;
        };
        let base = match self.due_ns {
            // Late, but not so late that a whole tick is missing: keep the grid, once.
            Some(due) if !self.late && t_ns > due + SPIN_AFTER_NS && t_ns < due + interval / 2 => {
                self.late = true;
                due
            }
            _ => {
                self.late = false;
                t_ns
            }
        };
        self.due_ns = Some(base + interval);
    }

    /// When the next command is due, once the rhythm is known.
    pub fn due_ns(&self) -> Option<u64> {
        self.due_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_the_lateness_peaks_and_forgets_them_slowly() {
        let mut s = SpinLead::default();
        assert_eq!(s.lead_ns(), MIN_LEAD_NS);
        // A machine that wakes 140 us late: lead 190 us.
        for _ in 0..10 {
            s.woke(1_000_000, 1_140_000);
        }
        assert_eq!(s.lead_ns(), 190_000);
        // One 5 ms preemption: capped.
        s.woke(1_000_000, 6_000_000);
        assert_eq!(s.lead_ns(), MAX_LEAD_NS);
        // Back to on-time wake-ups: the lead decays back to the minimum.
        for _ in 0..200 {
            s.woke(1_000_000, 1_010_000);
        }
        assert_eq!(s.lead_ns(), MIN_LEAD_NS);
        // Early returns count as on time.
        s.woke(1_000_000, 900_000);
        assert_eq!(s.lead_ns(), MIN_LEAD_NS);
    }

    const I: u64 = 10_000_000;

    #[test]
    fn one_late_command_leaves_the_grid_and_two_move_it() {
        let mut g = CommandGrid::default();
        g.published(0, None);
        assert_eq!(g.due_ns(), None);
        g.published(I, Some(I));
        assert_eq!(g.due_ns(), Some(2 * I));
        // A tick that waited 400 us for its light sample: the next is still due on the grid.
        g.published(2 * I + 400_000, Some(I));
        assert_eq!(g.due_ns(), Some(3 * I));
        // On time again: followed exactly, early or late within the poll's window.
        g.published(3 * I + 20_000, Some(I));
        assert_eq!(g.due_ns(), Some(4 * I + 20_000));
        // The daemon's grid moved 600 us: the first is taken as late, the second is followed.
        g.published(4 * I + 620_000, Some(I));
        assert_eq!(g.due_ns(), Some(5 * I + 20_000));
        g.published(5 * I + 620_000, Some(I));
        assert_eq!(g.due_ns(), Some(6 * I + 620_000));
        // After an outage (a missing tick) the grid restarts from the command.
        g.published(9 * I + 300_000, Some(I));
        assert_eq!(g.due_ns(), Some(10 * I + 300_000));
        // Forgetting the rhythm forgets the grid.
        g.published(10 * I, None);
        assert_eq!(g.due_ns(), None);
    }
}
