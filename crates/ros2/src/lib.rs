//! `lightseek-ros2`: lightseek's ROS 2 face, without DDS. What the `ros2-bridge` process
//! publishes and accepts, as pure functions of the bus payloads, so they are tested here and
//! the bridge only wires them to ros2-client (RustDDS) and iceoryx2. No control process
//! links this crate or any DDS. docs/ros2.md is the user's page.
//!
//! - [`msg`]: the ROS 2 messages, in CDR field order;
//! - [`odom`]: wheel states to `/odom`, `/tf`, `/joint_states` (REP 103/105);
//! - [`light`]: light samples to `/illuminance` with the sensor model's variance;
//! - [`battery`]: the OpenCR's battery to `/battery_state`;
//! - [`state`]: lightseek's mode and controller state to `/diagnostics`;
//! - [`gate`]: the checks `/cmd_vel` passes before it is a manual command;
//! - [`names`]: namespaced topics and frames; [`stamp`]: bus stamps to ROS time;
//! - [`config`]: `ros2.toml`, validated.

pub mod battery;
pub mod config;
pub mod gate;
pub mod light;
pub mod msg;
pub mod names;
pub mod odom;
pub mod stamp;
pub mod state;
