//! The recording's clock. The bus stamps everything with CLOCK_MONOTONIC (seconds since
//! boot: the daemon's tick, replay and every `t_*_ns` field rely on it), which Foxglove would
//! show as dates in 1970. So the MCAP log and publish times, and the time stamps of the
//! derived Foxglove messages, are Unix-epoch nanoseconds: the monotonic stamp plus one
//! offset, measured when the file is opened ([`ClockAnchor::now`]) and kept for the whole
//! file, so durations and order in a file are exactly the monotonic clock's. The payloads
//! keep the bus's monotonic stamps untouched (replay reads those, never the log time), and
//! every file's metadata holds the anchor, so either clock converts to the other.

use std::collections::BTreeMap;
use std::time::{SystemTime, UNIX_EPOCH};

/// One reading of both clocks: `unix_ns` (CLOCK_REALTIME) at `monotonic_ns` (CLOCK_MONOTONIC).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClockAnchor {
    /// CLOCK_MONOTONIC at the reading, nanoseconds.
    pub monotonic_ns: u64,
    /// The Unix time at the same instant, nanoseconds since 1970-01-01 UTC.
    pub unix_ns: u64,
}

impl ClockAnchor {
    /// No shift: log times stay monotonic (before a file is opened, and in unit tests).
    pub const MONOTONIC: ClockAnchor = ClockAnchor { monotonic_ns: 0, unix_ns: 0 };

    /// Reads both clocks now: the wall clock between two monotonic readings, anchored at
    /// their midpoint (the error is half the gap, well under a microsecond).
    pub fn now() -> ClockAnchor {
        let before = lightseek_runtime::clock::monotonic_ns();
        let unix_ns = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
        let after = lightseek_runtime::clock::monotonic_ns();
        ClockAnchor { monotonic_ns: before + (after.saturating_sub(before)) / 2, unix_ns }
    }

    /// Unix minus monotonic, nanoseconds (what is added to a bus stamp).
    pub fn offset_ns(&self) -> i128 {
        i128::from(self.unix_ns) - i128::from(self.monotonic_ns)
    }

    /// A bus stamp (CLOCK_MONOTONIC ns) as the file's log time (Unix ns). A stamp that would
    /// fall before 1970 (a wall clock set to 1970 on a board without a real-time clock) is
    /// clamped at 0.
    pub fn log_time(&self, monotonic_ns: u64) -> u64 {
        (i128::from(monotonic_ns) + self.offset_ns()).clamp(0, i128::from(u64::MAX)) as u64
    }

    /// The metadata keys a file carries for its clock.
    pub fn metadata(&self) -> BTreeMap<String, String> {
        [
            ("clock".to_owned(), CLOCK_NOTE.to_owned()),
            ("clock_anchor_monotonic_ns".to_owned(), self.monotonic_ns.to_string()),
            ("clock_anchor_unix_ns".to_owned(), self.unix_ns.to_string()),
            ("clock_offset_ns".to_owned(), self.offset_ns().to_string()),
        ]
        .into()
    }
}

/// The `clock` metadata value: what the two clocks in a file are.
pub const CLOCK_NOTE: &str = "log_time, publish_time and Foxglove message timestamps: Unix epoch ns = \
                              CLOCK_MONOTONIC ns + clock_offset_ns; payload t_*_ns fields: CLOCK_MONOTONIC ns";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bus_stamp_becomes_a_date_and_intervals_are_kept() {
        let a = ClockAnchor { monotonic_ns: 1_000_000_000, unix_ns: 1_797_525_307_000_000_000 };
        assert_eq!(a.log_time(1_000_000_000), 1_797_525_307_000_000_000);
        assert_eq!(a.log_time(1_010_000_007) - a.log_time(1_000_000_000), 10_000_007);
        assert_eq!(a.offset_ns(), 1_797_525_306_000_000_000);
        assert_eq!(ClockAnchor::MONOTONIC.log_time(42), 42);
        // A wall clock behind the monotonic one clamps instead of wrapping.
        assert_eq!(ClockAnchor { monotonic_ns: 100, unix_ns: 10 }.log_time(50), 0);
    }

    #[test]
    fn now_reads_todays_date() {
        let a = ClockAnchor::now();
        assert!(a.unix_ns > 1_700_000_000_000_000_000, "{a:?}");
        let t = lightseek_runtime::clock::monotonic_ns();
        let wall = SystemTime::now().duration_since(UNIX_EPOCH).unwrap().as_nanos() as i128;
        assert!((i128::from(a.log_time(t)) - wall).abs() < 50_000_000, "{a:?}");
        assert_eq!(a.metadata()["clock_offset_ns"], a.offset_ns().to_string());
    }
}
