//! Latency summaries from an HDR histogram of nanosecond samples, in the report's units (us).

use hdrhistogram::Histogram;
pub(crate) use lightseek_lab_stack::latency_report::Summary;

/// Highest latency a histogram tracks (10 s); larger samples saturate at it.
const MAX_TRACKED_NS: u64 = 10_000_000_000;

/// A fresh histogram of nanosecond latencies at 3 significant figures.
pub(crate) fn new_histogram() -> anyhow::Result<Histogram<u64>> {
    Ok(Histogram::new_with_bounds(1, MAX_TRACKED_NS, 3)?)
}

/// `a / b`, or `None` when `b` is not a positive number (no meaningful ratio).
pub(crate) fn ratio(a: f64, b: f64) -> Option<f64> {
    (b > 0.0 && a.is_finite() && b.is_finite()).then(|| a / b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_known_values() -> anyhow::Result<()> {
        let mut h = new_histogram()?;
        for v in 1..=1000u64 {
            h.record(v * 1_000)?; // 1 us .. 1000 us
        }
        let s = Summary::of(&h);
        assert_eq!(s.n, 1000);
        assert!((s.p50_us - 500.0).abs() < 1.0, "{s:?}");
        assert!((s.p90_us - 900.0).abs() < 1.0, "{s:?}");
        assert!((s.p99_us - 990.0).abs() < 1.0, "{s:?}");
        assert!((s.max_us - 1000.0).abs() < 1.0, "{s:?}");
        Ok(())
    }

    #[test]
    fn empty_histogram_is_all_zero() -> anyhow::Result<()> {
        let s = Summary::of(&new_histogram()?);
        assert_eq!(s.n, 0);
        assert_eq!(s.max_us, 0.0);
        Ok(())
    }

    #[test]
    fn ratio_needs_a_positive_denominator() {
        assert_eq!(ratio(3.0, 2.0), Some(1.5));
        assert_eq!(ratio(3.0, 0.0), None);
        assert_eq!(ratio(f64::NAN, 1.0), None);
    }
}
