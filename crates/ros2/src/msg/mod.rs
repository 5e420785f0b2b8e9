//! The ROS 2 messages lightseek speaks, field for field as their `.msg`/`.srv` files define
//! them: serde's field order is the CDR wire order, so any ROS 2 peer (rclcpp over Fast DDS
//! or Cyclone DDS, rclpy, a bare DDS reader with the same IDL) decodes them. Each type names
//! its ROS package and type ([`RosType`]); DDS calls it `<pkg>::msg::dds_::<Name>_`.

pub mod builtin;
pub mod covariance;
pub mod diagnostic;
pub mod geometry;
pub mod nav;
pub mod sensor;
pub mod std_srvs;
pub mod tf2;

/// A ROS 2 interface type: its package, kind (`msg` or `srv`) and name.
pub trait RosType {
    /// The package, e.g. `nav_msgs`.
    const PACKAGE: &'static str;
    /// The type's name in the package, e.g. `Odometry`.
    const NAME: &'static str;

    /// The name the DDS wire carries, e.g. `nav_msgs::msg::dds_::Odometry_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }
}

macro_rules! ros_type {
    ($ty:ty, $pkg:literal, $name:literal) => {
        impl $crate::msg::RosType for $ty {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
    };
}
pub(crate) use ros_type;

#[cfg(test)]
mod tests {
    use super::RosType;
    use super::geometry::Twist;
    use super::nav::Odometry;

    #[test]
    fn dds_names_follow_the_ros2_mangling() {
        assert_eq!(Twist::dds_type_name(), "geometry_msgs::msg::dds_::Twist_");
        assert_eq!(Odometry::dds_type_name(), "nav_msgs::msg::dds_::Odometry_");
    }
}
