//! Wheel odometry from encoder ticks (Dynamixel present position, 4096 ticks per revolution,
//! wrapping i32).

pub use lightseek_tb3::Pose;

use crate::kinematics::DiffDriveGeometry;

/// Dead reckoning from successive tick readings.
#[derive(Debug, Clone, Copy)]
pub struct Odometry {
    geometry: DiffDriveGeometry,
    rad_per_tick: f64,
    last: Option<(i32, i32)>,
    pose: Pose,
}

impl Odometry {
    /// Starts at `initial`; the first tick reading only anchors the counters, so the
    /// encoders' power-up position does not count as motion.
    pub fn new(geometry: DiffDriveGeometry, ticks_per_rev: u32, initial: Pose) -> Self {
        Odometry {
            geometry,
            rad_per_tick: std::f64::consts::TAU / f64::from(ticks_per_rev.max(1)),
            last: None,
            pose: initial,
        }
    }

    /// The dead-reckoned axle pose, heading wrapped to (-pi, pi].
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Integrates the motion since the previous reading (the first reading only anchors).
    /// Tick counters may wrap; the difference is taken modulo 2^32.
    pub fn update(&mut self, left_ticks: i32, right_ticks: i32) -> Pose {
        if let Some((l0, r0)) = self.last {
            let dl = f64::from(left_ticks.wrapping_sub(l0)) * self.rad_per_tick * self.geometry.wheel_radius_m;
            let dr = f64::from(right_ticks.wrapping_sub(r0)) * self.rad_per_tick * self.geometry.wheel_radius_m;
            self.advance(dl, dr);
        }
        self.last = Some((left_ticks, right_ticks));
        self.pose
    }

    /// Exact arc for wheel travels `dl`, `dr` (metres).
    fn advance(&mut self, dl: f64, dr: f64) {
        let ds = 0.5 * (dl + dr);
        let dth = (dr - dl) / self.geometry.wheel_separation_m;
        let p = &mut self.pose;
        // sin(x)/x form stays accurate for straight motion.
        let half = 0.5 * dth;
        let chord = if half.abs() < 1e-9 { ds } else { ds * half.sin() / half };
        let mid = p.theta_rad + half;
        p.x_m += chord * mid.cos();
        p.y_m += chord * mid.sin();
        p.theta_rad = wrap_angle(p.theta_rad + dth);
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI { r - std::f64::consts::TAU } else { r }
}
