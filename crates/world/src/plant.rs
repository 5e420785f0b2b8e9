//! Robot plants: the seed's holonomic point and the TurtleBot3 Burger's differential drive.
//!
//! Both integrate in closed form per step, so the result does not depend on the physics
//! step size beyond the zero-order hold of the command, and a step costs a few flops.

use std::f64::consts::{PI, TAU};

use lightseek_tb3::{
    MAX_WHEEL_RADPS, Pose, RADPS_PER_VELOCITY_UNIT, SENSOR_OFFSET_M, TICKS_PER_REV, WHEEL_RADIUS_M, WHEEL_SEPARATION_M,
};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::validate::{InvalidValue, finite, non_negative, positive};

/// Rejects a pose with a NaN or infinite coordinate, naming the coordinate.
pub(crate) fn validate_pose(pose: &Pose) -> Result<(), InvalidValue> {
    finite("x_m", pose.x_m)?;
    finite("y_m", pose.y_m)?;
    finite("theta_rad", pose.theta_rad)?;
    Ok(())
}

/// The axle-midpoint pose that puts a sensor `offset_m` ahead of the axle at
/// (`sensor_x_m`, `sensor_y_m`) with heading `theta_rad`.
///
/// Presets give a robot's start as the sensor point (where the light is measured, so the
/// distance to the lamp is what the reader sees), while the plant integrates the axle: this
/// is the one place that converts between the two.
pub fn axle_pose_for_sensor_at(sensor_x_m: f64, sensor_y_m: f64, theta_rad: f64, offset_m: f64) -> Pose {
    let (s, c) = theta_rad.sin_cos();
    Pose::new(sensor_x_m - offset_m * c, sensor_y_m - offset_m * s, theta_rad)
}

/// Where a sensor `offset_m` ahead of the axle is when the axle midpoint is at `axle`: the
/// inverse of [`axle_pose_for_sensor_at`].
pub fn sensor_point_of(axle: &Pose, offset_m: f64) -> Vector2<f64> {
    let (s, c) = axle.theta_rad.sin_cos();
    Vector2::new(axle.x_m + offset_m * c, axle.y_m + offset_m * s)
}

/// A NaN or infinite command is treated as "stop": a real driver never passes it to the
/// motor, and one bad value must not poison the plant state for the rest of the run.
fn sanitize(cmd: f64) -> f64 {
    if cmd.is_finite() { cmd } else { 0.0 }
}

/// The seed's single-integrator point robot: `p' = u`, no limits.
#[derive(Debug, Clone, PartialEq)]
pub struct HolonomicPoint {
    p: Vector2<f64>,
}

impl HolonomicPoint {
    /// A point at rest at (`x_m`, `y_m`).
    pub fn new(x_m: f64, y_m: f64) -> Self {
        HolonomicPoint { p: Vector2::new(x_m, y_m) }
    }

    /// Current position (also where the sensor is).
    pub fn position(&self) -> Vector2<f64> {
        self.p
    }

    /// Integrates `p' = u` over `dt_s` with `u` held constant (exact). A non-positive or
    /// non-finite `dt_s` is ignored; non-finite velocities count as zero.
    pub fn step(&mut self, dt_s: f64, ux_mps: f64, uy_mps: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        self.p.x += sanitize(ux_mps) * dt_s;
        self.p.y += sanitize(uy_mps) * dt_s;
    }
}

/// Physical parameters of the differential-drive plant. Default: TurtleBot3 Burger.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tb3PlantParams {
    /// Wheel radius; the default is the Burger's (`lightseek-tb3`).
    pub wheel_radius_m: f64,
    /// Distance between the two wheels' contact points.
    pub wheel_separation_m: f64,
    /// How far ahead of the axle midpoint, on the robot's x axis, the light sensor sits.
    pub sensor_offset_m: f64,
    /// Wheel speed limit; the default is the XL430 velocity limit 265 x 0.229 rpm.
    pub max_wheel_radps: f64,
    /// First-order actuator lag time constant; 0 means the wheels follow instantly.
    pub lag_tau_s: f64,
    /// Encoder resolution (Dynamixel present position ticks per wheel revolution).
    pub ticks_per_rev: u32,
}

impl Default for Tb3PlantParams {
    fn default() -> Self {
        Tb3PlantParams {
            wheel_radius_m: WHEEL_RADIUS_M,
            wheel_separation_m: WHEEL_SEPARATION_M,
            sensor_offset_m: SENSOR_OFFSET_M,
            max_wheel_radps: MAX_WHEEL_RADPS,
            lag_tau_s: 0.05,
            ticks_per_rev: TICKS_PER_REV,
        }
    }
}

impl Tb3PlantParams {
    /// Checks every physical parameter, naming the key that broke a rule.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        positive("wheel_radius_m", self.wheel_radius_m)?;
        positive("wheel_separation_m", self.wheel_separation_m)?;
        non_negative("sensor_offset_m", self.sensor_offset_m)?;
        positive("max_wheel_radps", self.max_wheel_radps)?;
        non_negative("lag_tau_s", self.lag_tau_s)?;
        if self.ticks_per_rev == 0 {
            return Err(InvalidValue::new("ticks_per_rev", 0, "must be positive"));
        }
        Ok(())
    }
}

/// `sin(x) / x`, accurate near 0 where the quotient would lose precision.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 { 1.0 - x * x / 6.0 } else { x.sin() / x }
}

/// Differential-drive unicycle; the pose is that of the wheel-axle midpoint.
///
/// Wheel quantities are `(left, right)` in each wheel's forward sense (positive drives the
/// robot forward); a fake device applies the TB3's reversed right-motor mounting itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Tb3Plant {
    params: Tb3PlantParams,
    x_m: f64,
    y_m: f64,
    /// Accumulated, not wrapped, so total rotation stays observable.
    theta_rad: f64,
    wheel_radps: [f64; 2],
    wheel_angle_rad: [f64; 2],
    /// `(dt_s, 1 - exp(-dt_s / tau))` of the last step: the exponential is only recomputed
    /// when the step size changes.
    lag_cache: (f64, f64),
}

impl Tb3Plant {
    /// A robot at rest at `pose`, wheel angles zero.
    pub fn new(params: Tb3PlantParams, pose: Pose) -> Result<Self, InvalidValue> {
        params.validate()?;
        validate_pose(&pose)?;
        Ok(Tb3Plant {
            params,
            x_m: pose.x_m,
            y_m: pose.y_m,
            theta_rad: pose.theta_rad,
            wheel_radps: [0.0; 2],
            wheel_angle_rad: [0.0; 2],
            lag_cache: (f64::NAN, 0.0),
        })
    }

    /// The physical parameters the plant was built with.
    pub fn params(&self) -> &Tb3PlantParams {
        &self.params
    }

    /// Axle-midpoint pose with the heading wrapped to [-pi, pi).
    pub fn pose(&self) -> Pose {
        Pose::new(self.x_m, self.y_m, (self.theta_rad + PI).rem_euclid(TAU) - PI)
    }

    /// Heading including every full turn since the start.
    pub fn heading_unwrapped_rad(&self) -> f64 {
        self.theta_rad
    }

    /// Where the light sensor is: `sensor_offset_m` ahead of the axle midpoint.
    pub fn sensor_point(&self) -> Vector2<f64> {
        sensor_point_of(&Pose::new(self.x_m, self.y_m, self.theta_rad), self.params.sensor_offset_m)
    }

    /// Actual (lagged, clamped) wheel speeds `(left, right)`.
    pub fn wheel_speeds_radps(&self) -> (f64, f64) {
        (self.wheel_radps[0], self.wheel_radps[1])
    }

    /// Body velocity `(v_mps, omega_radps)` from the actual wheel speeds.
    pub fn body_velocity(&self) -> (f64, f64) {
        let r = self.params.wheel_radius_m;
        let [l, rt] = self.wheel_radps;
        (0.5 * r * (l + rt), r * (rt - l) / self.params.wheel_separation_m)
    }

    /// Accumulated wheel angles `(left, right)`.
    pub fn wheel_angles_rad(&self) -> (f64, f64) {
        (self.wheel_angle_rad[0], self.wheel_angle_rad[1])
    }

    /// Sets the wheel angles, e.g. to start from the arbitrary encoder position a real
    /// Dynamixel reports at power-up.
    pub fn set_wheel_angles_rad(&mut self, left_rad: f64, right_rad: f64) {
        self.wheel_angle_rad = [sanitize(left_rad), sanitize(right_rad)];
    }

    /// Dynamixel-style present position `(left, right)`: `round(angle / 2pi * ticks_per_rev)`
    /// wrapped into i32 like the 4-byte register. Rounding (a half-tick shift of the encoder
    /// zero, physically equivalent to floor) keeps an angle summed in floating point from
    /// reading one tick short at exact multiples.
    pub fn encoder_ticks(&self) -> (i32, i32) {
        let ticks = |angle_rad: f64| -> i32 {
            let t = (angle_rad / TAU * f64::from(self.params.ticks_per_rev)).round();
            // f64 -> i64 saturates (far beyond any run), i64 -> i32 keeps the low 32 bits.
            (t as i64) as i32
        };
        (ticks(self.wheel_angle_rad[0]), ticks(self.wheel_angle_rad[1]))
    }

    /// Dynamixel-style present velocity `(left, right)` in 0.229 rpm units, rounded.
    pub fn present_velocity_raw(&self) -> (i32, i32) {
        let raw = |w: f64| (w / RADPS_PER_VELOCITY_UNIT).round() as i32;
        (raw(self.wheel_radps[0]), raw(self.wheel_radps[1]))
    }

    /// Advances `dt_s` with the wheel commands held constant.
    ///
    /// Commands are clamped to `+-max_wheel_radps`; the actual speeds follow through the
    /// exact discretisation of the first-order lag. The wheel angles advance by the exact
    /// integral of the lagged speed; the pose advances along the arc driven by the mean wheel
    /// speeds over the step (exact heading, chord via sinc so omega ~ 0 is safe). A
    /// non-positive or non-finite `dt_s` is ignored; non-finite commands count as zero.
    pub fn step(&mut self, dt_s: f64, left_cmd_radps: f64, right_cmd_radps: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let max = self.params.max_wheel_radps;
        let cmd = [sanitize(left_cmd_radps).clamp(-max, max), sanitize(right_cmd_radps).clamp(-max, max)];
        let tau = self.params.lag_tau_s;
        let mut mean = cmd;
        if tau > 0.0 {
            if self.lag_cache.0 != dt_s {
                self.lag_cache = (dt_s, -(-dt_s / tau).exp_m1());
            }
            let one_minus_alpha = self.lag_cache.1;
            let mean_gain = tau / dt_s * one_minus_alpha;
            for i in 0..2 {
                let err = self.wheel_radps[i] - cmd[i];
                mean[i] = cmd[i] + err * mean_gain;
                self.wheel_radps[i] = cmd[i] + err * (1.0 - one_minus_alpha);
            }
        } else {
            self.wheel_radps = cmd;
        }
        for (angle, w) in self.wheel_angle_rad.iter_mut().zip(mean) {
            *angle += w * dt_s;
        }

        let r = self.params.wheel_radius_m;
        let v = 0.5 * r * (mean[0] + mean[1]);
        let omega = r * (mean[1] - mean[0]) / self.params.wheel_separation_m;
        let half_turn = 0.5 * omega * dt_s;
        let chord = v * dt_s * sinc(half_turn);
        let (s, c) = (self.theta_rad + half_turn).sin_cos();
        self.x_m += chord * c;
        self.y_m += chord * s;
        self.theta_rad += omega * dt_s;
    }
}
