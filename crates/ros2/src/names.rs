//! Topic, service and frame names under a namespace, as turtlebot3_node forms them: a
//! namespace `tb3_0` gives topics `/tb3_0/odom` and frames `tb3_0/odom`, so several robots
//! share one DDS domain and one tf tree.

/// The names one bridge uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Names {
    namespace: String,
}

impl Names {
    /// Names under `namespace` (no slashes at either end; empty for none). Validated by
    /// the config ([`crate::config`]).
    pub fn new(namespace: &str) -> Names {
        Names { namespace: namespace.trim_matches('/').to_owned() }
    }

    /// The ROS namespace of the node and its topics: `/` or `/<ns>`.
    pub fn ros_namespace(&self) -> String {
        if self.namespace.is_empty() { "/".to_owned() } else { format!("/{}", self.namespace) }
    }

    /// A frame id: `base` or `<ns>/base`.
    pub fn frame(&self, base: &str) -> String {
        if self.namespace.is_empty() { base.to_owned() } else { format!("{}/{base}", self.namespace) }
    }

    /// A topic's full ROS name, e.g. `/tb3_0/odom`.
    pub fn topic(&self, base: &str) -> String {
        if self.namespace.is_empty() { format!("/{base}") } else { format!("/{}/{base}", self.namespace) }
    }

    /// The DDS topic a ROS 2 topic travels on: `rt` + its full name.
    pub fn dds_topic(&self, base: &str) -> String {
        format!("rt{}", self.topic(base))
    }
}

/// `odom`, the odometry's fixed frame (REP 105).
pub const ODOM_FRAME: &str = "odom";
/// `base_footprint`, the robot's frame on the floor below the axle (turtlebot3_node's child).
pub const BASE_FOOTPRINT_FRAME: &str = "base_footprint";
/// `base_link`, the frame turtlebot3_node stamps joint states with.
pub const BASE_LINK_FRAME: &str = "base_link";
/// The light sensor's frame (lightseek's own; RViz needs a static transform for it, see
/// docs/ros2.md).
pub const LIGHT_FRAME: &str = "light_sensor_link";
/// The wheel joints of the TurtleBot3 URDF.
pub const WHEEL_JOINTS: [&str; 2] = ["wheel_left_joint", "wheel_right_joint"];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_namespace_is_the_root() {
        let n = Names::new("");
        assert_eq!(n.ros_namespace(), "/");
        assert_eq!(n.topic("odom"), "/odom");
        assert_eq!(n.dds_topic("cmd_vel"), "rt/cmd_vel");
        assert_eq!(n.frame(ODOM_FRAME), "odom");
    }

    #[test]
    fn a_namespace_prefixes_topics_and_frames() {
        let n = Names::new("/tb3_0/");
        assert_eq!(n.ros_namespace(), "/tb3_0");
        assert_eq!(n.topic("odom"), "/tb3_0/odom");
        assert_eq!(n.dds_topic("odom"), "rt/tb3_0/odom");
        assert_eq!(n.frame(BASE_FOOTPRINT_FRAME), "tb3_0/base_footprint");
    }
}
