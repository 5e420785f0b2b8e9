//! "Found" over a whole run: the controller's `SOURCE_FOUND` telemetry bit (docs/bus.md) as the
//! demo's `summary.json` reports it, against the ground truth.

use lightseek_bus::{EscTelemetry, TelemetryFlags};

/// The controller reports it found the source and stands still (the bit, as everywhere).
fn is_found(t: &EscTelemetry) -> bool {
    t.flags.contains(TelemetryFlags::SOURCE_FOUND)
}

/// What the demo's run said about finding the source.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub(crate) struct FoundSummary {
    /// The last telemetry of the run reports found.
    pub found_at_end: bool,
    /// Seconds from the first telemetry to the first found report; `None`: never found.
    pub first_found_s: Option<f64>,
    /// Times it went from seeking to found (more than one: it resumed and found again).
    pub found_reports: u32,
    /// Seconds of the run spent reporting found.
    pub found_duration_s: f64,
    /// The farthest the sensor truly was from the lamp at a ground-truth row while the latest
    /// telemetry reported found; `None` if it never did.
    pub found_max_distance_m: Option<f64>,
}

/// Summarises the run's telemetry (in arrival order) against its ground truth.
pub(crate) fn summarize(telemetry: &[EscTelemetry], truth: &[lightseek_lab_stack::truth::TruthRow]) -> FoundSummary {
    let Some(first) = telemetry.first() else { return FoundSummary::default() };
    let mut s = FoundSummary { found_at_end: telemetry.last().is_some_and(is_found), ..FoundSummary::default() };
    let mut was_found = false;
    let mut since_ns = 0;
    for t in telemetry {
        let found = is_found(t);
        if found && !was_found {
            s.found_reports += 1;
            s.first_found_s.get_or_insert(t.t_ns.saturating_sub(first.t_ns) as f64 * 1e-9);
            since_ns = t.t_ns;
        }
        if !found && was_found {
            s.found_duration_s += t.t_ns.saturating_sub(since_ns) as f64 * 1e-9;
        }
        was_found = found;
    }
    if let (true, Some(last)) = (was_found, telemetry.last()) {
        s.found_duration_s += last.t_ns.saturating_sub(since_ns) as f64 * 1e-9;
    }
    // The latest telemetry at or before each truth row, both on CLOCK_MONOTONIC.
    let mut i = 0;
    for r in truth {
        while i + 1 < telemetry.len() && telemetry[i + 1].t_ns <= r.mono_ns {
            i += 1;
        }
        if telemetry.get(i).is_some_and(|t| t.t_ns <= r.mono_ns && is_found(t)) {
            let d = r.distance();
            s.found_max_distance_m = Some(s.found_max_distance_m.map_or(d, |m: f64| m.max(d)));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tel(t_ns: u64, found: bool) -> EscTelemetry {
        let mut t = EscTelemetry::zeroed();
        t.t_ns = t_ns;
        if found {
            t.flags.insert(TelemetryFlags::SOURCE_FOUND);
        }
        t
    }

    #[test]
    fn summary_counts_found_episodes_and_the_distance_while_found() {
        let s = 1_000_000_000;
        // Seeking 0..10 s, found 10..20 s, seeking 20..25 s (the lamp moved), found 25..30 s.
        let telemetry: Vec<EscTelemetry> =
            (0..=30).map(|k| tel(100 * s + k * s, (10..20).contains(&k) || k >= 25)).collect();
        let row = |k: u64, x: f64| {
            let text = format!(
                "{}\n{k}.0,{},{x},0,0,0,0,1000,0,0,0,0,0\n",
                lightseek_lab_stack::truth::COLUMNS.join(","),
                100 * s + k * s
            );
            lightseek_lab_stack::truth::parse(&text, "test").unwrap().remove(0)
        };
        let truth = [row(5, 1.0), row(12, 0.04), row(19, 0.03), row(22, 0.6), row(27, 0.02)];
        let f = summarize(&telemetry, &truth);
        assert!(f.found_at_end);
        assert_eq!(f.first_found_s, Some(10.0));
        assert_eq!(f.found_reports, 2);
        assert!((f.found_duration_s - 15.0).abs() < 1e-9, "{f:?}");
        assert_eq!(f.found_max_distance_m, Some(0.04));
        assert_eq!(summarize(&[], &truth), FoundSummary::default());
    }
}
