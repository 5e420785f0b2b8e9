//! The recording's channel names: the bus topics as recorded (JSON, schema from the bus
//! layout) and the derived channels Foxglove shows without setup. The layout file in
//! `deploy/foxglove/lightseek-layout.json` refers to these names.

use lightseek_bus::ProcessKind;

/// Raw bus topic: every `LightSample`.
pub const LIGHT: &str = "/bus/light";
/// Raw bus topic: every `WheelCommand`.
pub const WHEEL_CMD: &str = "/bus/wheel_cmd";
/// Raw bus topic: every `WheelState`.
pub const WHEEL_STATE: &str = "/bus/wheel_state";
/// Raw bus topic: every `EscTelemetry`.
pub const TELEMETRY: &str = "/bus/telemetry";
/// Raw bus topic: the simulator's `GroundTruth` (only in loopback).
pub const GROUND_TRUTH: &str = "/bus/ground_truth";
/// Raw bus topic: the daemon's `ModeState` (docs/operating.md).
pub const MODE: &str = "/bus/mode";
/// Raw bus topic: every `ModeRequest` (`lightseek seek`, the ROS 2 process).
pub const MODE_REQUEST: &str = "/bus/mode_request";
/// Raw bus topic: every `ManualCommand` (teleop), as sent: refused ones too.
pub const MANUAL_CMD: &str = "/bus/manual_cmd";
/// Raw bus topic: the motor bridge's `Battery` (an OpenCR only).
pub const BATTERY: &str = "/bus/battery";

/// Raw bus topic: one process's `Health`.
pub fn health(kind: ProcessKind) -> String {
    format!("/bus/health/{}", kind.service_segment())
}

/// Derived (foxglove.PoseInFrame, frame `odom`): the robot's axle pose from its wheel encoders.
pub const ODOM_POSE: &str = "/odom/pose";
/// Derived (foxglove.PosesInFrame, frame `odom`): the odometry path so far (decimated).
pub const ODOM_PATH: &str = "/odom/path";
/// Derived (foxglove.PoseInFrame, frame `world`): the true sensor pose (simulator only).
pub const TRUTH_POSE: &str = "/truth/pose";
/// Derived (foxglove.PosesInFrame, frame `world`): the true path (simulator only).
pub const TRUTH_PATH: &str = "/truth/path";
/// Derived (foxglove.SceneUpdate, frame `world`): the lamp, when its position is known.
pub const LAMP: &str = "/lamp";
/// The other robots of the fleet, where the fleet link places them (`fleet_peer`).
pub const FLEET: &str = "/fleet/peers";
/// Derived (foxglove.FrameTransforms): `world` -> `odom` where the robot started, when known.
pub const TF: &str = "/tf";
/// Derived (JSON): the light value and the objective.
pub const PLOT_LIGHT: &str = "/plot/light";
/// Derived (JSON): the ESC state: a, J, the gradient estimate and its norm, the demand.
pub const PLOT_ESC: &str = "/plot/esc";
/// Derived (JSON): the wheel command with its flags spelled out.
pub const PLOT_CMD: &str = "/plot/cmd";

/// Derived (JSON): one process's health with names for state, fault and counters.
pub fn plot_health(kind: ProcessKind) -> String {
    format!("/plot/health/{}", kind.service_segment())
}
