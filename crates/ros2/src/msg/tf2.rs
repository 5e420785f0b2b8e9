//! `tf2_msgs`.

use serde::{Deserialize, Serialize};

use super::geometry::TransformStamped;
use super::ros_type;

/// `tf2_msgs/TFMessage`, what `/tf` carries.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}
ros_type!(TfMessage, "tf2_msgs", "TFMessage");
