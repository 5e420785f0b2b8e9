//! Shrinking a failing schedule: drop faults one at a time, then halve durations, keeping
//! each change while the run still breaks the same invariant; what is left is the smallest
//! schedule this search finds, printed so a user can rerun it.

use super::invariants::Invariant;
use super::runner::{ExploreError, Explorer, Verdict};
use super::schedule::{Kind, Schedule};
use lightseek_tb3_sim::faults::FaultKind as WorldFault;

/// A shrunk failure.
#[derive(Debug, Clone)]
pub struct Shrunk {
    /// The smallest failing schedule found, and its run.
    pub verdict: Verdict,
    /// The invariant kept broken.
    pub invariant: Invariant,
    /// Missions run while shrinking.
    pub runs: usize,
}

/// Shortest duration a halving goes to.
const MIN_DURATION_S: f64 = 0.01;

/// Shrinks `failing` (a verdict with a violation) in at most `max_runs` missions.
///
/// # Errors
/// A mission could not run.
pub fn shrink(explorer: &Explorer, failing: &Verdict, max_runs: usize) -> Result<Shrunk, ExploreError> {
    let Some(invariant) = failing.violations.first().map(|v| v.invariant) else {
        return Ok(Shrunk { verdict: failing.clone(), invariant: Invariant::Limits, runs: 0 });
    };
    let mut best = failing.clone();
    let mut runs = 0;
    let still_fails = |s: &Schedule, runs: &mut usize| -> Result<Option<Verdict>, ExploreError> {
        *runs += 1;
        let v = explorer.run(failing.seed, s)?;
        Ok(v.violations.iter().any(|x| x.invariant == invariant).then_some(v))
    };
    let mut changed = true;
    while changed && runs < max_runs {
        changed = false;
        let mut i = 0;
        while i < best.schedule.items.len() && runs < max_runs {
            match still_fails(&best.schedule.without(i), &mut runs)? {
                Some(v) => {
                    best = v;
                    changed = true;
                }
                None => i += 1,
            }
        }
        for i in 0..best.schedule.items.len() {
            if runs >= max_runs {
                break;
            }
            let item = best.schedule.items[i];
            if item.kind == Kind::World(WorldFault::Reset) || item.duration_s < 2.0 * MIN_DURATION_S {
                continue;
            }
            let mut s = best.schedule.clone();
            s.items[i].duration_s = ((item.duration_s * 500.0).round() / 1000.0).max(MIN_DURATION_S);
            if let Some(v) = still_fails(&s, &mut runs)? {
                best = v;
                changed = true;
            }
        }
    }
    Ok(Shrunk { verdict: best, invariant, runs })
}
