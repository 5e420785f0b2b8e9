//! What the recorder computes from the bus for Foxglove: odometry (the same dead reckoning
//! the controller runs, from the recorded wheel states), a decimated path, the true pose and
//! the lamp from the simulator's ground truth, and the `world` -> `odom` transform where the
//! robot started.

use foxglove::messages::{
    Color, CylinderPrimitive, Duration, FrameTransform, FrameTransforms, Pose, PoseInFrame, PosesInFrame, Quaternion,
    SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use lightseek_bus::{FleetPeer, GroundTruth, PeerFlags, WheelState};
use lightseek_core::Odometry;
use lightseek_tb3::{DiffDriveGeometry, SENSOR_OFFSET_M, TICKS_PER_REV};

/// A path point is kept when the robot moved this far from the last kept one.
const PATH_STEP_M: f64 = 0.01;
/// At most this many path points; past it every other point goes (the path keeps its shape).
const PATH_MAX_POINTS: usize = 4000;

/// A log time (Unix-epoch nanoseconds, [`crate::clock`]) as a Foxglove timestamp.
pub fn stamp(t_ns: u64) -> Timestamp {
    Timestamp::new((t_ns / 1_000_000_000) as u32, (t_ns % 1_000_000_000) as u32)
}

/// A planar pose as a Foxglove pose.
pub fn pose(x_m: f64, y_m: f64, theta_rad: f64) -> Pose {
    let h = theta_rad / 2.0;
    Pose {
        position: Some(Vector3 { x: x_m, y: y_m, z: 0.0 }),
        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: h.sin(), w: h.cos() }),
    }
}

/// A path that keeps a point every [`PATH_STEP_M`] and thins itself past [`PATH_MAX_POINTS`].
#[derive(Debug, Default)]
pub struct Path {
    points: Vec<(f64, f64, f64)>,
}

impl Path {
    /// Adds a pose if it is far enough from the last one kept.
    pub fn push(&mut self, x_m: f64, y_m: f64, theta_rad: f64) {
        if let Some(&(x0, y0, _)) = self.points.last()
            && (x_m - x0).hypot(y_m - y0) < PATH_STEP_M
        {
            return;
        }
        if self.points.len() >= PATH_MAX_POINTS {
            let mut i = 0;
            self.points.retain(|_| {
                i += 1;
                i % 2 == 1
            });
        }
        self.points.push((x_m, y_m, theta_rad));
    }

    /// The path as a Foxglove message.
    pub fn message(&self, t_ns: u64, frame: &str) -> PosesInFrame {
        PosesInFrame {
            timestamp: Some(stamp(t_ns)),
            frame_id: frame.to_owned(),
            poses: self.points.iter().map(|&(x, y, th)| pose(x, y, th)).collect(),
        }
    }

    /// Points kept.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True before the first point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// Odometry from recorded wheel states (axle pose in the `odom` frame, starting at 0).
#[derive(Debug)]
pub struct OdomTrack {
    odometry: Odometry,
    last_seq: u64,
    /// The decimated path.
    pub path: Path,
}

impl Default for OdomTrack {
    fn default() -> Self {
        OdomTrack {
            odometry: Odometry::new(DiffDriveGeometry::TB3_BURGER, TICKS_PER_REV, lightseek_tb3::Pose::default()),
            last_seq: 0,
            path: Path::default(),
        }
    }
}

impl OdomTrack {
    /// Integrates one wheel state (repeats by `seq` are ignored); returns the new pose.
    pub fn update(&mut self, w: &WheelState) -> lightseek_tb3::Pose {
        if w.seq != self.last_seq {
            self.last_seq = w.seq;
            let p = self.odometry.update(w.left_ticks, w.right_ticks);
            self.path.push(p.x_m, p.y_m, p.theta_rad);
        }
        self.odometry.pose()
    }

    /// The dead-reckoned axle pose.
    pub fn pose(&self) -> lightseek_tb3::Pose {
        self.odometry.pose()
    }

    /// The pose as a Foxglove message.
    pub fn message(&self, t_ns: u64) -> PoseInFrame {
        let p = self.odometry.pose();
        PoseInFrame {
            timestamp: Some(stamp(t_ns)),
            frame_id: "odom".into(),
            pose: Some(pose(p.x_m, p.y_m, p.theta_rad)),
        }
    }
}

/// The true axle pose: the ground truth gives the sensor point, which sits
/// [`SENSOR_OFFSET_M`] ahead of the axle.
pub fn truth_axle(g: &GroundTruth) -> (f64, f64, f64) {
    (g.x_m - SENSOR_OFFSET_M * g.theta_rad.cos(), g.y_m - SENSOR_OFFSET_M * g.theta_rad.sin(), g.theta_rad)
}

/// `world` -> `odom`: the true axle pose at the recording's first ground truth, where
/// odometry (which starts at 0) was anchored. Exact when the recorder starts with the stack.
pub fn world_to_odom(first: &GroundTruth, t_ns: u64) -> FrameTransforms {
    let (x, y, th) = truth_axle(first);
    let p = pose(x, y, th);
    FrameTransforms {
        transforms: vec![FrameTransform {
            timestamp: Some(stamp(t_ns)),
            parent_frame_id: "world".into(),
            child_frame_id: "odom".into(),
            translation: p.position,
            rotation: p.orientation,
        }],
    }
}

/// The lamp as a yellow sphere at the source position (frame `world`).
pub fn lamp(g: &GroundTruth, t_ns: u64) -> SceneUpdate {
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(stamp(t_ns)),
            frame_id: "world".into(),
            id: "lamp".into(),
            spheres: vec![SpherePrimitive {
                pose: Some(pose(g.src_x_m, g.src_y_m, 0.0)),
                size: Some(Vector3 { x: 0.12, y: 0.12, z: 0.12 }),
                color: Some(Color { r: 1.0, g: 0.85, b: 0.1, a: 1.0 }),
            }],
            ..Default::default()
        }],
    }
}

/// The separation the fleet design keeps between sensor points (docs/fleet.md).
pub const PEER_SEPARATION_M: f64 = 0.30;
/// A peer's entity stays this long after its last record: a silent robot fades out.
pub const PEER_LIFETIME_S: i32 = 1;

/// Another robot of the fleet where this robot's fleet link places it (frame `odom`: the
/// link maps it into this robot's controller frame): its sensor point, the disc this robot
/// keeps its own sensor out of (0.30 m plus both robots' drift bounds), and its id and mode.
/// One entity per robot id, replaced by each record and gone a second after the last.
pub fn peer(p: &FleetPeer, t_ns: u64) -> SceneUpdate {
    let found = p.flags.contains(PeerFlags::SOURCE_FOUND);
    let colour =
        if found { Color { r: 0.2, g: 0.8, b: 0.3, a: 1.0 } } else { Color { r: 0.2, g: 0.5, b: 1.0, a: 1.0 } };
    let keep_out_m = PEER_SEPARATION_M + p.pos_bound_m.max(0.0);
    let label = format!("robot {}{}", p.robot_id, if found { " (found)" } else { "" });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(stamp(t_ns)),
            frame_id: "odom".into(),
            id: format!("robot-{}", p.robot_id),
            lifetime: Some(Duration::new(PEER_LIFETIME_S, 0)),
            spheres: vec![SpherePrimitive {
                pose: Some(pose(p.x_m, p.y_m, p.heading_rad)),
                size: Some(Vector3 { x: 0.05, y: 0.05, z: 0.05 }),
                color: Some(colour),
            }],
            cylinders: vec![CylinderPrimitive {
                pose: Some(pose(p.x_m, p.y_m, 0.0)),
                size: Some(Vector3 { x: 2.0 * keep_out_m, y: 2.0 * keep_out_m, z: 0.005 }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(Color { a: 0.15, ..colour }),
            }],
            texts: vec![TextPrimitive {
                pose: Some(pose(p.x_m, p.y_m + 0.08, 0.0)),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: Some(colour),
                text: label,
            }],
            ..Default::default()
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_keeps_a_point_per_centimetre_and_thins_itself() {
        let mut p = Path::default();
        for i in 0..10 {
            p.push(f64::from(i) * 0.001, 0.0, 0.0);
        }
        assert_eq!(p.len(), 1);
        for i in 0..(2 * PATH_MAX_POINTS) {
            p.push(i as f64 * 0.02, 0.0, 0.0);
        }
        assert!(p.len() <= PATH_MAX_POINTS && p.len() > PATH_MAX_POINTS / 2, "{}", p.len());
    }

    #[test]
    fn odometry_from_recorded_ticks_drives_forward() {
        let mut o = OdomTrack::default();
        let mut w = WheelState::zeroed();
        w.seq = 1;
        o.update(&w);
        // One wheel revolution on both sides: 2 pi r forward.
        (w.seq, w.left_ticks, w.right_ticks) = (2, 4096, 4096);
        let p = o.update(&w);
        assert!((p.x_m - std::f64::consts::TAU * 0.033).abs() < 1e-12 && p.y_m.abs() < 1e-12);
        // A repeat changes nothing.
        assert_eq!(o.update(&w), p);
    }

    #[test]
    fn a_peer_is_one_entity_per_robot_in_odom_with_its_keep_out_disc() {
        let mut p = FleetPeer::zeroed();
        (p.robot_id, p.x_m, p.y_m, p.pos_bound_m) = (3, 1.0, -0.5, 0.05);
        p.flags = PeerFlags::SOURCE_FOUND | PeerFlags::POSITION_VALID;
        let u = peer(&p, 2_000_000_000);
        let e = &u.entities[0];
        assert_eq!((e.id.as_str(), e.frame_id.as_str()), ("robot-3", "odom"));
        assert_eq!(e.lifetime.map(|d| d.sec()), Some(1));
        let disc = e.cylinders[0].size.unwrap_or_default();
        assert!((disc.x - 0.70).abs() < 1e-12, "{disc:?}");
        assert_eq!(e.texts[0].text, "robot 3 (found)");
        let at = e.spheres[0].pose.and_then(|p| p.position).unwrap_or_default();
        assert_eq!((at.x, at.y), (1.0, -0.5));
    }

    #[test]
    fn truth_axle_is_behind_the_sensor() {
        let mut g = GroundTruth::zeroed();
        (g.x_m, g.y_m, g.theta_rad) = (1.0, 2.0, std::f64::consts::FRAC_PI_2);
        let (x, y, _) = truth_axle(&g);
        assert!((x - 1.0).abs() < 1e-12 && (y - (2.0 - SENSOR_OFFSET_M)).abs() < 1e-12);
        let tf = world_to_odom(&g, 5);
        assert_eq!(tf.transforms[0].child_frame_id, "odom");
    }
}
