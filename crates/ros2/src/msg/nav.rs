//! `nav_msgs`.

use serde::{Deserialize, Serialize};

use super::builtin::Header;
use super::geometry::{PoseWithCovariance, TwistWithCovariance};
use super::ros_type;

/// `nav_msgs/Odometry`: the pose in `header.frame_id` (odom), the twist in `child_frame_id`
/// (base_footprint).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame.
    pub header: Header,
    /// The body frame the twist is in.
    pub child_frame_id: String,
    /// Pose.
    pub pose: PoseWithCovariance,
    /// Twist.
    pub twist: TwistWithCovariance,
}
ros_type!(Odometry, "nav_msgs", "Odometry");
