//! `WheelState` (encoder ticks and wheel speeds from the motor bridge) to what
//! turtlebot3_node publishes from the same registers: `/odom` (odom -> base_footprint,
//! REP 105), its transform on `/tf`, and `/joint_states`.
//!
//! The pose is dead-reckoned from the ticks (exact arcs, `lightseek_core::Odometry`); the
//! twist is the measured wheel speeds through the drive's geometry, in base_footprint (REP
//! 103: x forward, z up). Joint positions are the wheel angles since the bridge's first
//! reading, unwrapped; velocities are rad/s (sensor_msgs/JointState's unit; turtlebot3_node
//! puts m/s there).

use lightseek_bus::{WheelState, WheelStateFlags};
use lightseek_core::{DiffDriveGeometry, Odometry as DeadReckoning, Pose as PlanarPose};
use lightseek_tb3::{TICKS_PER_REV, WheelSpeeds, wheels_to_twist};

use crate::msg::builtin::{Header, Time};
use crate::msg::covariance::Covariance6;
use crate::msg::geometry::{
    Point, Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist, TwistWithCovariance, Vector3,
};
use crate::msg::nav::Odometry;
use crate::msg::sensor::JointState;
use crate::msg::tf2::TfMessage;
use crate::names::{BASE_FOOTPRINT_FRAME, BASE_LINK_FRAME, Names, ODOM_FRAME, WHEEL_JOINTS};

/// Planar odometry's covariance: what a wheel-only estimate can say. z, roll and pitch are
/// fixed by the floor (tiny variance, as ROS planar drivers give), x, y and yaw drift.
const POSE_VARIANCES: [f64; 6] = [0.05, 0.05, 1e-9, 1e-9, 1e-9, 0.0873];
/// Twist variances: measured wheel speeds, the lateral ones fixed by the wheels.
const TWIST_VARIANCES: [f64; 6] = [0.001, 1e-9, 1e-9, 1e-9, 1e-9, 0.001];

/// The odometry a bridge keeps from the wheel states it reads.
#[derive(Debug, Clone)]
pub struct OdomTracker {
    geometry: DiffDriveGeometry,
    rad_per_tick: f64,
    reckoning: DeadReckoning,
    last_ticks: Option<(i32, i32)>,
    joint_rad: [f64; 2],
    speeds: WheelSpeeds,
    t_ns: u64,
    updates: u64,
    bad_speeds: u64,
    device_errors: u64,
}

impl OdomTracker {
    /// Starts at the origin of `odom`, heading 0 (the first reading only anchors).
    pub fn new(geometry: DiffDriveGeometry) -> OdomTracker {
        OdomTracker {
            geometry,
            rad_per_tick: std::f64::consts::TAU / f64::from(TICKS_PER_REV),
            reckoning: DeadReckoning::new(geometry, TICKS_PER_REV, PlanarPose::default()),
            last_ticks: None,
            joint_rad: [0.0; 2],
            speeds: WheelSpeeds::default(),
            t_ns: 0,
            updates: 0,
            bad_speeds: 0,
            device_errors: 0,
        }
    }

    /// Takes one wheel state. A state whose device transaction failed repeats old ticks and
    /// speeds, so it is counted and nothing else: the time stays the last good reading's, so
    /// `/odom` is stamped with when its twist was measured and ages while the device fails
    /// (the bridge stops publishing it at 1 s), rather than a fresh stamp on the last twist.
    /// A non-finite speed is read as 0 and counted.
    pub fn update(&mut self, ws: &WheelState) {
        if ws.flags.contains(WheelStateFlags::DEVICE_ERROR) {
            self.device_errors += 1;
            return;
        }
        self.t_ns = ws.t_ns;
        self.reckoning.update(ws.left_ticks, ws.right_ticks);
        if let Some((l0, r0)) = self.last_ticks {
            self.joint_rad[0] += f64::from(ws.left_ticks.wrapping_sub(l0)) * self.rad_per_tick;
            self.joint_rad[1] += f64::from(ws.right_ticks.wrapping_sub(r0)) * self.rad_per_tick;
        }
        self.last_ticks = Some((ws.left_ticks, ws.right_ticks));
        let finite = |v: f64, bad: &mut u64| {
            if v.is_finite() {
                v
            } else {
                *bad += 1;
                0.0
            }
        };
        self.speeds = WheelSpeeds {
            left_radps: finite(ws.left_radps, &mut self.bad_speeds),
            right_radps: finite(ws.right_radps, &mut self.bad_speeds),
        };
        self.updates += 1;
    }

    /// Wheel states taken (not counting failed transactions).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Non-finite wheel speeds read as 0.
    pub fn bad_speeds(&self) -> u64 {
        self.bad_speeds
    }

    /// Wheel states from a failed device transaction (ignored).
    pub fn device_errors(&self) -> u64 {
        self.device_errors
    }

    /// Monotonic time of the newest good wheel state, 0 before the first.
    pub fn t_ns(&self) -> u64 {
        self.t_ns
    }

    /// The dead-reckoned pose in `odom`.
    pub fn pose(&self) -> PlanarPose {
        self.reckoning.pose()
    }

    /// Wheel angles since the first reading, rad (left, right).
    pub fn joint_rad(&self) -> [f64; 2] {
        self.joint_rad
    }

    /// `/odom` stamped `stamp`.
    pub fn odometry(&self, names: &Names, stamp: Time) -> Odometry {
        let p = self.pose();
        let t = wheels_to_twist(self.speeds, &self.geometry);
        Odometry {
            header: Header { stamp, frame_id: names.frame(ODOM_FRAME) },
            child_frame_id: names.frame(BASE_FOOTPRINT_FRAME),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point { x: p.x_m, y: p.y_m, z: 0.0 },
                    orientation: Quaternion::from_yaw(p.theta_rad),
                },
                covariance: Covariance6::diagonal(POSE_VARIANCES),
            },
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: Vector3 { x: t.linear_mps, y: 0.0, z: 0.0 },
                    angular: Vector3 { x: 0.0, y: 0.0, z: t.angular_radps },
                },
                covariance: Covariance6::diagonal(TWIST_VARIANCES),
            },
        }
    }

    /// The odom -> base_footprint transform for `/tf`.
    pub fn transform(&self, names: &Names, stamp: Time) -> TfMessage {
        let p = self.pose();
        TfMessage {
            transforms: vec![TransformStamped {
                header: Header { stamp, frame_id: names.frame(ODOM_FRAME) },
                child_frame_id: names.frame(BASE_FOOTPRINT_FRAME),
                transform: Transform {
                    translation: Vector3 { x: p.x_m, y: p.y_m, z: 0.0 },
                    rotation: Quaternion::from_yaw(p.theta_rad),
                },
            }],
        }
    }

    /// `/joint_states` for the two wheel joints.
    pub fn joint_state(&self, names: &Names, stamp: Time) -> JointState {
        JointState {
            header: Header { stamp, frame_id: names.frame(BASE_LINK_FRAME) },
            name: WHEEL_JOINTS.iter().map(|n| (*n).to_owned()).collect(),
            position: self.joint_rad.to_vec(),
            velocity: vec![self.speeds.left_radps, self.speeds.right_radps],
            effort: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(left_ticks: i32, right_ticks: i32, left_radps: f64, right_radps: f64) -> WheelState {
        let mut ws = WheelState::zeroed();
        ws.t_ns = 1;
        ws.left_ticks = left_ticks;
        ws.right_ticks = right_ticks;
        ws.left_radps = left_radps;
        ws.right_radps = right_radps;
        ws
    }

    #[test]
    fn one_wheel_turn_forward_is_one_circumference() {
        let names = Names::new("");
        let mut o = OdomTracker::new(DiffDriveGeometry::TB3_BURGER);
        o.update(&state(100, 100, 0.0, 0.0));
        o.update(&state(100 + 4096, 100 + 4096, 5.0, 5.0));
        let odom = o.odometry(&names, Time::default());
        let circ = std::f64::consts::TAU * 0.033;
        assert!((odom.pose.pose.position.x - circ).abs() < 1e-12, "{odom:?}");
        assert!(odom.pose.pose.position.y.abs() < 1e-12);
        // 5 rad/s on both wheels: 0.165 m/s forward, no turn.
        assert!((odom.twist.twist.linear.x - 0.165).abs() < 1e-12);
        assert_eq!(odom.twist.twist.angular.z, 0.0);
        assert_eq!(odom.header.frame_id, "odom");
        assert_eq!(odom.child_frame_id, "base_footprint");
        let js = o.joint_state(&names, Time::default());
        assert_eq!(js.name, ["wheel_left_joint", "wheel_right_joint"]);
        assert!((js.position[0] - std::f64::consts::TAU).abs() < 1e-12);
        assert_eq!(js.velocity, [5.0, 5.0]);
    }

    #[test]
    fn turning_in_place_rotates_the_transform() {
        let names = Names::new("tb3_0");
        let mut o = OdomTracker::new(DiffDriveGeometry::TB3_BURGER);
        o.update(&state(0, 0, 0.0, 0.0));
        // Wheels opposite by a quarter turn of the robot: arc = sep/2 * pi/2 each.
        let arc_m = 0.080 * std::f64::consts::FRAC_PI_2;
        let ticks = (arc_m / 0.033 / std::f64::consts::TAU * 4096.0).round() as i32;
        o.update(&state(-ticks, ticks, -1.0, 1.0));
        let tf = o.transform(&names, Time::default());
        let t = &tf.transforms[0];
        assert_eq!((t.header.frame_id.as_str(), t.child_frame_id.as_str()), ("tb3_0/odom", "tb3_0/base_footprint"));
        let yaw = t.transform.rotation.yaw_rad();
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 2e-3, "{yaw}");
        // -1/+1 rad/s: 2 * 0.033 / 0.160 rad/s counter-clockwise.
        let odom = o.odometry(&names, Time::default());
        assert!((odom.twist.twist.angular.z - 0.4125).abs() < 1e-12);
    }

    #[test]
    fn ticks_wrap_and_bad_readings_do_not_move_it() {
        let names = Names::new("");
        let mut o = OdomTracker::new(DiffDriveGeometry::TB3_BURGER);
        o.update(&state(i32::MAX - 10, i32::MAX - 10, 0.0, 0.0));
        o.update(&state(i32::MIN + 9, i32::MIN + 9, f64::NAN, f64::INFINITY));
        // 20 ticks forward across the wrap.
        assert!((o.joint_rad()[0] - 20.0 * std::f64::consts::TAU / 4096.0).abs() < 1e-12);
        assert_eq!(o.bad_speeds(), 2);
        let mut failed = state(0, 0, 9.0, 9.0);
        failed.flags = WheelStateFlags::DEVICE_ERROR;
        o.update(&failed);
        assert_eq!(o.updates(), 2);
        let odom = o.odometry(&names, Time::default());
        assert_eq!(odom.twist.twist.linear.x, 0.0);
        // Only the 20 ticks: 20 / 4096 x 2 pi x 0.033 m = 1.012 mm.
        assert!((odom.pose.pose.position.x - 20.0 / 4096.0 * std::f64::consts::TAU * 0.033).abs() < 1e-12);
    }

    #[test]
    fn a_failing_device_does_not_refresh_the_last_twist() {
        let names = Names::new("");
        let mut o = OdomTracker::new(DiffDriveGeometry::TB3_BURGER);
        let mut good = state(0, 0, 5.0, 5.0);
        good.t_ns = 1_000_000_000;
        o.update(&good);
        // The OpenCR dies at 1 s: the motor bridge goes on at 50 Hz with DEVICE_ERROR, old
        // ticks and the last speeds (5 rad/s, 0.165 m/s) for 2 s.
        for k in 1..=100u64 {
            let mut failed = state(0, 0, 5.0, 5.0);
            failed.t_ns = 1_000_000_000 + k * 20_000_000;
            failed.flags = WheelStateFlags::DEVICE_ERROR;
            o.update(&failed);
        }
        assert_eq!((o.updates(), o.device_errors()), (1, 100));
        // Before: t_ns 3.0 s, so /odom went on fresh-stamped at 0.165 m/s. Now the time stays
        // the good reading's, 1.0 s: at 3.0 s that is 2 s old, past the bridge's 1 s, so no
        // /odom; inside the first second it is stamped 1.0 s, when 0.165 m/s was measured.
        assert_eq!(o.t_ns(), 1_000_000_000);
        let odom = o.odometry(&names, Time::from_unix_ns(o.t_ns() as i64));
        assert_eq!(odom.header.stamp, Time { sec: 1, nanosec: 0 });
        assert!((odom.twist.twist.linear.x - 0.165).abs() < 1e-12);
        // The device comes back at 3.02 s, standing: fresh again, twist 0.
        let mut back = state(0, 0, 0.0, 0.0);
        back.t_ns = 3_020_000_000;
        o.update(&back);
        assert_eq!(o.t_ns(), 3_020_000_000);
        assert_eq!(o.odometry(&names, Time::default()).twist.twist.linear.x, 0.0);
    }
}
