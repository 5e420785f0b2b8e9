//! Bus stamps (CLOCK_MONOTONIC) to ROS stamps (the system clock, as rclcpp's `now()` gives
//! without a simulation clock): ROS tools compare stamps with their own wall clock (tf's
//! lookups, RViz's message filters), so a monotonic stamp would be decades old to them.

use crate::msg::builtin::Time;

/// The offset from CLOCK_MONOTONIC to CLOCK_REALTIME, read by the host from both clocks at
/// once; the conversion is then pure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClockOffset {
    /// `realtime_ns - monotonic_ns` at the reading.
    pub realtime_minus_monotonic_ns: i64,
}

impl ClockOffset {
    /// From one reading of both clocks.
    pub fn new(monotonic_ns: u64, realtime_ns: i64) -> ClockOffset {
        ClockOffset { realtime_minus_monotonic_ns: realtime_ns.saturating_sub(monotonic_ns as i64) }
    }

    /// The ROS stamp of monotonic time `t_ns` (a bus stamp).
    pub fn stamp(&self, t_ns: u64) -> Time {
        Time::from_unix_ns((t_ns as i64).saturating_add(self.realtime_minus_monotonic_ns))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bus_stamp_lands_on_the_wall_clock() {
        // Monotonic 5 s read together with wall 1_766_563_200 s.
        let off = ClockOffset::new(5_000_000_000, 1_766_563_200_000_000_000);
        let t = off.stamp(5_250_000_000);
        assert_eq!(t, Time { sec: 1_766_563_200, nanosec: 250_000_000 });
    }
}
