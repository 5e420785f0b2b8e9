//! The fleet's shared frame: each robot's odometry starts at (0, 0, 0) where the robot really
//! stood, and the user's tape measurement of that start places the odometry frame in the
//! shared one. [`DriftBound`] is how far that mapping can be off by now, from the robot's own
//! odometry and the error bounds it was given (derivation in docs/fleet.md, "Drift").

use std::f64::consts::{PI, TAU};

use lightseek_tb3::Pose;

/// Wraps an angle to (-pi, pi].
fn wrap_rad(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Where a robot's odometry frame sits in the shared frame: its measured start pose (axle
/// midpoint, heading), which is the odometry's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedFrame {
    origin: Pose,
}

impl SharedFrame {
    /// The odometry frame whose origin is `origin` in the shared frame.
    pub const fn new(origin: Pose) -> Self {
        SharedFrame { origin }
    }

    /// The odometry's origin in the shared frame.
    pub fn origin(&self) -> Pose {
        self.origin
    }

    /// An odometry pose in the shared frame (heading wrapped to (-pi, pi]).
    pub fn to_shared(&self, odom: &Pose) -> Pose {
        let (s, c) = self.origin.theta_rad.sin_cos();
        Pose::new(
            self.origin.x_m + c * odom.x_m - s * odom.y_m,
            self.origin.y_m + s * odom.x_m + c * odom.y_m,
            wrap_rad(self.origin.theta_rad + odom.theta_rad),
        )
    }

    /// A shared-frame pose in this robot's odometry frame: the inverse of [`Self::to_shared`].
    pub fn to_odom(&self, shared: &Pose) -> Pose {
        let (s, c) = self.origin.theta_rad.sin_cos();
        let (dx, dy) = (shared.x_m - self.origin.x_m, shared.y_m - self.origin.y_m);
        Pose::new(c * dx + s * dy, -s * dx + c * dy, wrap_rad(shared.theta_rad - self.origin.theta_rad))
    }
}

/// A bound on how far a robot's shared-frame pose (odometry through [`SharedFrame`]) is from
/// the truth, grown from its own odometry: start position error `e_p`, start heading error
/// `e_h`, and a wheel-radius scale error `|s| <= e_r` common to both wheels give
/// `|p_err| <= e_p + e_h |D| + e_r * sum |dp| (1 + |theta|)` and `|theta_err| <= e_h + e_r |theta|`,
/// with `D` the odometry's displacement and `theta` its unwrapped heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftBound {
    start_position_m: f64,
    start_heading_rad: f64,
    wheel_radius_scale: f64,
    /// `sum |dp| (1 + |theta|)` so far.
    weighted_path_m: f64,
    path_m: f64,
    heading_unwrapped_rad: f64,
    last: Option<Pose>,
}

impl DriftBound {
    /// A bound for a start measured within `start_position_m` and `start_heading_rad`, with
    /// wheels whose true radius is within a fraction `wheel_radius_scale` of the nominal.
    /// Negative or non-finite bounds count as 0.
    pub fn new(start_position_m: f64, start_heading_rad: f64, wheel_radius_scale: f64) -> Self {
        let clean = |v: f64| if v.is_finite() { v.max(0.0) } else { 0.0 };
        DriftBound {
            start_position_m: clean(start_position_m),
            start_heading_rad: clean(start_heading_rad),
            wheel_radius_scale: clean(wheel_radius_scale),
            weighted_path_m: 0.0,
            path_m: 0.0,
            heading_unwrapped_rad: 0.0,
            last: None,
        }
    }

    /// Takes the odometry's newest pose (its own frame; the first call only anchors). Call
    /// it at the odometry's rate: the path is summed from chords, so each update's turn
    /// should stay well under a radian. A non-finite pose is ignored.
    pub fn update(&mut self, odom: &Pose) {
        if !odom.is_finite() {
            return;
        }
        if let Some(last) = self.last {
            let step_m = (odom.x_m - last.x_m).hypot(odom.y_m - last.y_m);
            let turn_rad = wrap_rad(odom.theta_rad - last.theta_rad);
            let mid_rad = (self.heading_unwrapped_rad + 0.5 * turn_rad).abs();
            self.weighted_path_m += step_m * (1.0 + mid_rad);
            self.path_m += step_m;
            self.heading_unwrapped_rad += turn_rad;
        }
        self.last = Some(*odom);
    }

    /// The bound on the position error in the shared frame now.
    pub fn position_m(&self) -> f64 {
        let displacement_m = self.last.map_or(0.0, |p| p.x_m.hypot(p.y_m));
        self.start_position_m + self.start_heading_rad * displacement_m + self.wheel_radius_scale * self.weighted_path_m
    }

    /// The bound on the heading error now.
    pub fn heading_rad(&self) -> f64 {
        self.start_heading_rad + self.wheel_radius_scale * self.heading_unwrapped_rad.abs()
    }

    /// Distance the odometry says the axle travelled.
    pub fn path_m(&self) -> f64 {
        self.path_m
    }

    /// The odometry's heading, every turn counted.
    pub fn heading_unwrapped_rad(&self) -> f64 {
        self.heading_unwrapped_rad
    }
}
