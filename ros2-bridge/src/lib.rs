//! The ROS 2 bridge process: wires `lightseek-ros2`'s mapping to the bus (iceoryx2) on one
//! side and to DDS (ros2-client over RustDDS, no ROS install) on the other. One loop, no
//! executor threads beyond RustDDS's own: drain the bus, take from DDS, publish on schedule.
//!
//! - [`process`]: the command line and the runtime skeleton;
//! - [`bus`]: the iceoryx2 ports; [`dds`]: the ROS 2 ports; [`wire`]: serde types as ROS messages;
//! - [`requests`]: service calls waiting for the daemon's answer;
//! - [`run`]: the loop.

pub mod bus;
pub mod dds;
pub mod process;
pub mod requests;
pub mod run;
pub mod wire;
