//! The `[controller]` section: everything the tick needs (timing, the sensor period it expects,
//! the drive it commands, ESC and GEKF gains), shared by `lightseekd.toml` and the presets.
//!
//! [`ControllerConfig`] is plain data as written in TOML; [`ControllerConfig::validate`] is the
//! only way to get a [`ValidControllerConfig`], which is what [`crate::Control`] runs on.

use lightseek_config::{InvalidValue, positive};
use lightseek_core::{ControllerParams, Esc, EscParams, GekfParams};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits, TICKS_PER_REV};
use serde::{Deserialize, Serialize};

/// The `[controller]` section as written, before validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Control tick period. `lightseekd` runs at it unless its `rate_hz` is given (then the
    /// period is `1 / rate_hz`, and an inline `[controller]`'s `dt_s` must agree with it).
    pub dt_s: f64,
    /// The sensor period the controller expects (the GEKF's nominal measurement interval).
    pub sample_period_s: f64,
    /// No new sample for this long means stale input: the robot stops. Default
    /// [`DEFAULT_TIMEOUT_PERIODS`] x `sample_period_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_timeout_s: Option<f64>,
    /// A bit-identical value for this long means a frozen sensor (a dithering robot under
    /// real light never reads exactly the same for long): treated as stale. 0 turns it off.
    #[serde(default = "default_frozen_timeout_s")]
    pub frozen_timeout_s: f64,
    /// A reading below this many of the smallest step the sensor has shown is coarse: its
    /// noise can be below one step, so it may repeat bit for bit while the robot moves
    /// slowly (a 4 lx BH1750 step in dim light far from the lamp). 0 turns it off.
    #[serde(default = "default_frozen_coarse_steps")]
    pub frozen_coarse_steps: f64,
    /// The frozen timeout for a coarse reading, never shorter than `frozen_timeout_s`
    /// (docs/tuning-tb3.md, "Frozen or quantised").
    #[serde(default = "default_frozen_coarse_timeout_s")]
    pub frozen_coarse_timeout_s: f64,
    /// What the planar demand drives.
    #[serde(default)]
    pub drive: DriveConfig,
    /// The extremum seeking controller (`lightseek_core::EscParams`).
    pub esc: EscParams,
    /// The gradient-estimating filter (`lightseek_core::GekfParams`).
    pub gekf: GekfParams,
}

/// `sample_timeout_s` defaults to this many sample periods: one late sample is tolerated, a
/// silent sensor stops the robot within a few periods.
pub const DEFAULT_TIMEOUT_PERIODS: f64 = 3.0;

/// The daemon's long-standing frozen-sensor timeout.
pub const DEFAULT_FROZEN_TIMEOUT_S: f64 = 1.0;

fn default_frozen_timeout_s() -> f64 {
    DEFAULT_FROZEN_TIMEOUT_S
}

/// A reading below 50 steps is coarse: with 1 % relative noise it is below a third of a step
/// there, and repeats for a second are likely while the light barely changes.
pub const DEFAULT_FROZEN_COARSE_STEPS: f64 = 50.0;

/// A coarse reading must stay unchanged this long to count as frozen.
pub const DEFAULT_FROZEN_COARSE_TIMEOUT_S: f64 = 5.0;

fn default_frozen_coarse_steps() -> f64 {
    DEFAULT_FROZEN_COARSE_STEPS
}

fn default_frozen_coarse_timeout_s() -> f64 {
    DEFAULT_FROZEN_COARSE_TIMEOUT_S
}

fn default_ticks_per_rev() -> u32 {
    TICKS_PER_REV
}

/// What the controller's planar velocity (of the sensor point) is turned into.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DriveConfig {
    /// The seed's point robot: the planar demand is the velocity itself, unlimited. Offline
    /// simulation only; `lightseekd` drives wheels and refuses it.
    Holonomic {},
    /// A differential-drive robot whose sensor sits ahead of the axle (the TurtleBot3).
    DiffDrive {
        /// Wheel radius, track and sensor offset the mapping and the odometry use.
        #[serde(default)]
        geometry: DiffDriveGeometry,
        /// Commanded limits; each may tighten the Burger's ([`DriveLimits::TB3_BURGER`]),
        /// never widen it.
        #[serde(default)]
        limits: DriveLimits,
        /// Encoder ticks per wheel revolution, for odometry.
        #[serde(default = "default_ticks_per_rev")]
        ticks_per_rev: u32,
    },
}

impl DriveConfig {
    /// The TurtleBot3 Burger: its geometry, limits and encoders.
    pub const TB3_BURGER: DriveConfig = DriveConfig::DiffDrive {
        geometry: DiffDriveGeometry::TB3_BURGER,
        limits: DriveLimits::TB3_BURGER,
        ticks_per_rev: TICKS_PER_REV,
    };

    /// True for the point robot.
    pub fn is_holonomic(&self) -> bool {
        matches!(self, DriveConfig::Holonomic {})
    }
}

impl Default for DriveConfig {
    fn default() -> Self {
        DriveConfig::TB3_BURGER
    }
}

/// Seconds to nanoseconds on the controller's clock (rounded), the one conversion every caller
/// that feeds the tick or derives its timeouts uses.
pub fn seconds_to_ns(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

impl ControllerConfig {
    /// The gains and timing as `lightseek-core` takes them.
    pub fn params(&self) -> ControllerParams {
        ControllerParams { dt_s: self.dt_s, sample_period_s: self.sample_period_s, esc: self.esc, gekf: self.gekf }
    }

    /// `sample_timeout_s`, or its default from the sample period.
    pub fn effective_sample_timeout_s(&self) -> f64 {
        self.sample_timeout_s.unwrap_or(DEFAULT_TIMEOUT_PERIODS * self.sample_period_s)
    }

    /// Checks every rule (core's for timing, ESC and GEKF; the drive's here) and returns the
    /// only value [`crate::Control`] accepts.
    pub fn validate(&self) -> Result<ValidControllerConfig, InvalidValue> {
        // Core validates dt_s, sample_period_s, esc.* and gekf.* (naming them under
        // `controller.`); building the Esc runs it.
        let esc = Esc::new(self.params())?;
        let sample_timeout_s = positive("controller.sample_timeout_s", self.effective_sample_timeout_s())?;
        if !(self.frozen_timeout_s.is_finite() && self.frozen_timeout_s >= 0.0) {
            return Err(InvalidValue::new(
                "controller.frozen_timeout_s",
                self.frozen_timeout_s,
                "must be finite and >= 0 (0 = off)",
            ));
        }
        if !(self.frozen_coarse_steps.is_finite() && self.frozen_coarse_steps >= 0.0) {
            return Err(InvalidValue::new(
                "controller.frozen_coarse_steps",
                self.frozen_coarse_steps,
                "must be finite and >= 0 (0 = off)",
            ));
        }
        if !(self.frozen_coarse_timeout_s.is_finite() && self.frozen_coarse_timeout_s >= 0.0) {
            return Err(InvalidValue::new(
                "controller.frozen_coarse_timeout_s",
                self.frozen_coarse_timeout_s,
                "must be finite and >= 0",
            ));
        }
        validate_drive(&self.drive)?;
        Ok(ValidControllerConfig {
            config: self.clone(),
            sample_timeout_ns: seconds_to_ns(sample_timeout_s),
            frozen_timeout_ns: seconds_to_ns(self.frozen_timeout_s),
            // Never shorter than the plain timeout (the daemon may override that one alone).
            frozen_coarse_timeout_ns: seconds_to_ns(self.frozen_coarse_timeout_s.max(self.frozen_timeout_s)),
            esc,
        })
    }
}

fn validate_drive(drive: &DriveConfig) -> Result<(), InvalidValue> {
    let DriveConfig::DiffDrive { geometry, limits, ticks_per_rev } = drive else { return Ok(()) };
    for (key, v) in [
        ("controller.drive.geometry.wheel_radius_m", geometry.wheel_radius_m),
        ("controller.drive.geometry.wheel_separation_m", geometry.wheel_separation_m),
        ("controller.drive.geometry.sensor_offset_m", geometry.sensor_offset_m),
    ] {
        positive(key, v)?;
    }
    // Each may tighten the Burger's, never widen it: the one rule.
    limits
        .check_tightens(&DriveLimits::TB3_BURGER)
        .map_err(|e| InvalidValue::new(&format!("controller.drive.limits.{}", e.field), e.value, e.to_string()))?;
    if *ticks_per_rev == 0 {
        return Err(InvalidValue::new("controller.drive.ticks_per_rev", 0, "must be >= 1"));
    }
    Ok(())
}

/// A controller config that passed [`ControllerConfig::validate`]; nothing else builds one.
///
/// To change a value (the daemon's overrides), change the [`ControllerConfig`] and validate
/// again.
#[derive(Debug, Clone)]
pub struct ValidControllerConfig {
    config: ControllerConfig,
    sample_timeout_ns: u64,
    frozen_timeout_ns: u64,
    frozen_coarse_timeout_ns: u64,
    /// A controller built from the params at validation, cloned by every [`crate::Control`]
    /// so building one cannot fail.
    esc: Esc,
}

impl ValidControllerConfig {
    /// The validated values, as written (defaults not filled in).
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Back to plain data, e.g. to apply an override and validate again.
    pub fn into_config(self) -> ControllerConfig {
        self.config
    }

    /// The gains and timing as `lightseek-core` takes them.
    pub fn params(&self) -> ControllerParams {
        self.config.params()
    }

    /// Control tick period.
    pub fn dt_s(&self) -> f64 {
        self.config.dt_s
    }

    /// The sensor period the controller expects.
    pub fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s
    }

    /// No new sample for longer than this is stale input (default filled in).
    pub fn sample_timeout_ns(&self) -> u64 {
        self.sample_timeout_ns
    }

    /// An unchanged value for longer than this is a frozen sensor; 0 = off.
    pub fn frozen_timeout_ns(&self) -> u64 {
        self.frozen_timeout_ns
    }

    /// The frozen timeout for a coarse reading (below `frozen_coarse_steps` of the smallest
    /// step seen); 0 when the frozen check is off.
    pub fn frozen_coarse_timeout_ns(&self) -> u64 {
        if self.frozen_timeout_ns == 0 { 0 } else { self.frozen_coarse_timeout_ns }
    }

    /// Readings below this many of the smallest step seen are coarse; 0 = never.
    pub fn frozen_coarse_steps(&self) -> f64 {
        self.config.frozen_coarse_steps
    }

    /// What the planar demand drives.
    pub fn drive(&self) -> &DriveConfig {
        &self.config.drive
    }

    /// A fresh controller in its initial state.
    pub(crate) fn new_esc(&self) -> Esc {
        self.esc.clone()
    }
}
