//! `builtin_interfaces` and `std_msgs/Header`.

use serde::{Deserialize, Serialize};

use super::ros_type;

/// `builtin_interfaces/Time`: seconds and nanoseconds since the Unix epoch (ROS time is the
/// system clock unless a simulation clock is used).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, below 1e9.
    pub nanosec: u32,
}
ros_type!(Time, "builtin_interfaces", "Time");

impl Time {
    /// The stamp of `ns` nanoseconds since the Unix epoch (clamped to what `i32` seconds hold).
    pub fn from_unix_ns(ns: i64) -> Time {
        let sec = ns.div_euclid(1_000_000_000).clamp(i64::from(i32::MIN), i64::from(i32::MAX));
        let nanosec = ns.rem_euclid(1_000_000_000);
        Time { sec: sec as i32, nanosec: nanosec as u32 }
    }

    /// Nanoseconds since the Unix epoch.
    pub fn unix_ns(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }
}

/// `std_msgs/Header`: when and in which frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Time of the data.
    pub stamp: Time,
    /// The coordinate frame the data is in.
    pub frame_id: String,
}
ros_type!(Header, "std_msgs", "Header");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unix_ns_splits_into_seconds_and_nanoseconds() {
        let t = Time::from_unix_ns(1_766_563_200_123_456_789);
        assert_eq!(t, Time { sec: 1_766_563_200, nanosec: 123_456_789 });
        assert_eq!(t.unix_ns(), 1_766_563_200_123_456_789);
        assert_eq!(Time::from_unix_ns(-1), Time { sec: -1, nanosec: 999_999_999 });
    }
}
