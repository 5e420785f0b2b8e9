//! Stage 1 of the tick: where the robot is. The wheels' odometry gives the heading the drive
//! mapping needs and, for the GEKF's displacement model, the sensor point's track; the point
//! robot has no wheels, so its track is the integral of the demand it was given.

use lightseek_core::{Odometry, Pose};

use crate::config::DriveConfig;
use crate::reading::WheelReading;
use crate::tick::PlanarDemand;
use crate::track::PointTrack;

/// What moves: wheels with odometry, or the point robot that goes where it is told.
#[derive(Debug)]
enum Body {
    Wheels {
        odometry: Odometry,
        /// How far ahead of the axle the sensor sits: the tracked point.
        sensor_offset_m: f64,
        /// `seq` of the last reading integrated.
        last_seq: u64,
    },
    Point {
        /// The integrated demand: where the point robot is.
        p: [f64; 2],
        /// The demand it holds until the next tick.
        u: PlanarDemand,
        /// When `p` was last advanced.
        t_ns: u64,
    },
}

/// The robot's motion between ticks: its heading and, when the estimator needs it, the
/// sensor point's recent positions.
#[derive(Debug)]
pub(crate) struct Motion {
    body: Body,
    track: Option<PointTrack>,
}

impl Motion {
    /// Starts at the origin, heading 0, at `t0_ns`; `track` keeps the sensor point's
    /// positions (the displacement model's input).
    pub(crate) fn new(drive: &DriveConfig, track: bool, t0_ns: u64) -> Self {
        let body = match *drive {
            DriveConfig::Holonomic {} => Body::Point { p: [0.0; 2], u: PlanarDemand::default(), t_ns: t0_ns },
            DriveConfig::DiffDrive { geometry, ticks_per_rev, .. } => Body::Wheels {
                odometry: Odometry::new(geometry, ticks_per_rev, Pose::default()),
                sensor_offset_m: geometry.sensor_offset_m,
                last_seq: 0,
            },
        };
        Motion { body, track: track.then(PointTrack::default) }
    }

    /// Brings the motion up to `now_ns` with the newest wheel reading (a repeated `seq` is
    /// skipped; the point robot ignores wheels) and returns the heading the demand is mapped
    /// with (0 for the point robot).
    pub(crate) fn advance(&mut self, now_ns: u64, wheels: Option<WheelReading>) -> f64 {
        match &mut self.body {
            Body::Wheels { odometry, sensor_offset_m, last_seq } => {
                if let Some(w) = wheels.filter(|w| w.seq != *last_seq) {
                    *last_seq = w.seq;
                    let pose = odometry.update(w.left_ticks, w.right_ticks);
                    if let Some(track) = &mut self.track {
                        let d = *sensor_offset_m;
                        // An unstamped reading is placed at the tick that received it.
                        let t_ns = if w.t_ns == 0 { now_ns } else { w.t_ns };
                        track.push(t_ns, [pose.x_m + d * pose.theta_rad.cos(), pose.y_m + d * pose.theta_rad.sin()]);
                    }
                }
                odometry.pose().theta_rad
            }
            Body::Point { p, u, t_ns } => {
                if let Some(track) = &mut self.track {
                    // The point robot goes exactly where it is told: its position is the
                    // integral of the demand held since the last tick.
                    let dt_s = now_ns.saturating_sub(*t_ns) as f64 * 1e-9;
                    p[0] += u.ux_mps * dt_s;
                    p[1] += u.uy_mps * dt_s;
                    *t_ns = now_ns;
                    track.push(now_ns, *p);
                }
                0.0
            }
        }
    }

    /// The demand the point robot follows until the next tick (the wheels ignore it: their
    /// motion comes back through the encoders).
    pub(crate) fn hold(&mut self, demand: PlanarDemand) {
        if let Body::Point { u, .. } = &mut self.body {
            *u = demand;
        }
    }

    /// Where the sensor point was at `t_ns`; `None` without a track or before its first
    /// position.
    pub(crate) fn point_at(&self, t_ns: u64) -> Option<[f64; 2]> {
        self.track.as_ref().and_then(|t| t.at(t_ns))
    }

    /// Where the sensor point is now: the odometry's pose moved ahead by the sensor offset
    /// (`None` before the first wheel reading), or the point robot's integrated demand.
    pub(crate) fn sensor_point(&self) -> Option<[f64; 2]> {
        match &self.body {
            Body::Wheels { odometry, sensor_offset_m, last_seq } => (*last_seq != 0).then(|| {
                let p = odometry.pose();
                [p.x_m + sensor_offset_m * p.theta_rad.cos(), p.y_m + sensor_offset_m * p.theta_rad.sin()]
            }),
            Body::Point { p, .. } => Some(*p),
        }
    }

    /// The pose odometry believes; `None` for the point robot.
    pub(crate) fn pose(&self) -> Option<Pose> {
        match &self.body {
            Body::Wheels { odometry, .. } => Some(odometry.pose()),
            Body::Point { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use lightseek_tb3::{DiffDriveGeometry, DriveLimits};

    use super::*;

    /// 4096 ticks per revolution, 33 mm wheels, 160 mm apart, the sensor 100 mm ahead.
    const DRIVE: DriveConfig = DriveConfig::DiffDrive {
        geometry: DiffDriveGeometry { wheel_radius_m: 0.033, wheel_separation_m: 0.160, sensor_offset_m: 0.1 },
        limits: DriveLimits::TB3_BURGER,
        ticks_per_rev: 4096,
    };

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15
    }

    fn wheels(seq: u64, t_ns: u64, left_ticks: i32, right_ticks: i32) -> Option<WheelReading> {
        Some(WheelReading { seq, t_ns, left_ticks, right_ticks })
    }

    #[test]
    fn wheels_give_the_heading_and_the_sensor_points_track() {
        let mut m = Motion::new(&DRIVE, true, 0);
        // The first reading anchors the encoders: no motion, the point 0.1 m ahead.
        assert_eq!(m.advance(10, wheels(1, 5, 1000, 1000)), 0.0);
        assert_eq!(m.point_at(5), Some([0.1, 0.0]));
        // Half a revolution forward on both wheels: pi * 0.033 m straight ahead.
        assert_eq!(m.advance(20, wheels(2, 15, 3048, 3048)), 0.0);
        let ds = std::f64::consts::PI * 0.033;
        assert_eq!(m.point_at(15), Some([ds + 0.1, 0.0]));
        assert!(close(m.point_at(10).unwrap(), [0.5 * ds + 0.1, 0.0]));
        // The right wheel alone a quarter turn: the robot turns left by
        // (pi/2 * 0.033) / 0.16 rad.
        let theta = m.advance(30, wheels(3, 25, 3048, 4072));
        assert!((theta - std::f64::consts::FRAC_PI_2 * 0.033 / 0.160).abs() < 1e-15, "{theta}");
        assert!((theta - 0.323_976_742_401_447).abs() < 1e-15, "{theta}");
        let pose = m.pose().unwrap();
        let p = m.point_at(25).unwrap();
        assert_eq!(p, [pose.x_m + 0.1 * theta.cos(), pose.y_m + 0.1 * theta.sin()]);
    }

    #[test]
    fn a_repeated_reading_is_skipped_and_an_unstamped_one_is_placed_at_the_tick() {
        let mut m = Motion::new(&DRIVE, true, 0);
        m.advance(10, wheels(1, 0, 0, 0));
        assert_eq!(m.point_at(10), Some([0.1, 0.0]));
        // The same seq with other ticks: not integrated.
        m.advance(20, wheels(1, 0, 4096, 4096));
        assert_eq!(m.pose().unwrap().x_m, 0.0);
        m.advance(30, wheels(2, 0, 4096, 4096));
        let x = 2.0 * std::f64::consts::PI * 0.033;
        assert_eq!(m.pose().unwrap().x_m, x);
        assert_eq!(m.point_at(30), Some([x + 0.1, 0.0]));
        assert!(close(m.point_at(20).unwrap(), [0.5 * x + 0.1, 0.0]));
        // No reading: the heading is odometry's.
        assert_eq!(m.advance(40, None), 0.0);
    }

    #[test]
    fn without_a_track_there_is_no_point() {
        let mut m = Motion::new(&DRIVE, false, 0);
        m.advance(10, wheels(1, 5, 0, 0));
        m.advance(20, wheels(2, 15, 4096, 4096));
        assert_eq!(m.point_at(15), None);
        assert_eq!(m.pose().unwrap().x_m, 2.0 * std::f64::consts::PI * 0.033);
    }

    #[test]
    fn the_point_robot_integrates_the_demand_it_holds_and_ignores_wheels() {
        let mut m = Motion::new(&DriveConfig::Holonomic {}, true, 1_000);
        assert_eq!(m.advance(1_000, wheels(1, 0, 4096, 0)), 0.0);
        assert_eq!(m.point_at(1_000), Some([0.0, 0.0]));
        m.hold(PlanarDemand { ux_mps: 0.2, uy_mps: -0.1 });
        // 0.5 s at (0.2, -0.1) m/s.
        m.advance(500_001_000, wheels(2, 0, 8192, 0));
        assert!(close(m.point_at(500_001_000).unwrap(), [0.1, -0.05]));
        m.hold(PlanarDemand { ux_mps: 0.0, uy_mps: 0.4 });
        m.advance(750_001_000, None);
        assert!(close(m.point_at(750_001_000).unwrap(), [0.1, 0.05]));
        assert_eq!(m.pose(), None);
    }
}
