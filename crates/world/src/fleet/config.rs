//! The fleet file: which scenario every robot runs, where each robot starts as a user would
//! measure it with a tape (axle midpoint or sensor, metres and degrees in the shared frame),
//! and, for the simulator only, how wrong the wheels and the tape are. Every rule names the
//! key it checks (`robots[2].heading_deg`).

use lightseek_config::{ConfigError, InvalidValue, parse_config};
use lightseek_tb3::{Pose, SENSOR_OFFSET_M};
use serde::{Deserialize, Serialize};

use super::separation::bodies_overlap;
use crate::plant::axle_pose_for_sensor_at;
use crate::world::PoseReference;

/// Largest wheel-radius error accepted: beyond it the wheels are not a TB3's.
const MAX_WHEEL_RADIUS_ERROR: f64 = 0.2;
/// Largest start-heading error accepted (about 29 degrees).
const MAX_START_HEADING_ERROR_RAD: f64 = 0.5;
/// Largest start-position error accepted.
const MAX_START_POSITION_ERROR_M: f64 = 1.0;
/// Largest sensor gain error accepted.
const MAX_SENSOR_GAIN_ERROR: f64 = 0.5;
/// Largest sensor offset accepted (lx): a BH1750 reads up to 54612 lx.
const MAX_SENSOR_OFFSET_LX: f64 = 1000.0;

fn default_seed() -> u64 {
    1
}

/// One robot's start, as measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotStart {
    /// The robot's id in the fleet (1-65535; its bus prefix and fleet messages carry it).
    pub id: u16,
    /// Shared-frame x of the measured point.
    pub x_m: f64,
    /// Shared-frame y of the measured point.
    pub y_m: f64,
    /// Heading from the shared x axis, counter-clockwise, in degrees (a protractor's unit).
    pub heading_deg: f64,
    /// Which point was measured: the wheel axle's midpoint (default: where odometry's
    /// origin is) or the light sensor.
    #[serde(default)]
    pub reference: PoseReference,
}

impl RobotStart {
    /// The measured start as the axle pose odometry starts from, for a sensor
    /// `sensor_offset_m` ahead of the axle.
    pub fn axle_pose(&self, sensor_offset_m: f64) -> Pose {
        let theta_rad = self.heading_deg.to_radians();
        match self.reference {
            PoseReference::Axle => Pose::new(self.x_m, self.y_m, theta_rad),
            PoseReference::Sensor => axle_pose_for_sensor_at(self.x_m, self.y_m, theta_rad, sensor_offset_m),
        }
    }
}

/// The simulator's deliberate errors: magnitudes each robot draws a sign or direction for
/// (`OdometryError::draw`, `SensorCalibration::draw`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimError {
    /// Wheel-radius error as a fraction (0.02: the true radius is 2 % off the nominal).
    pub wheel_radius: f64,
    /// Start-heading error.
    pub start_heading_rad: f64,
    /// Start-position error.
    pub start_position_m: f64,
    /// Sensor gain error as a fraction (0.05: a sensor reads 5 % high or low).
    pub sensor_gain: f64,
    /// Sensor offset error, in the field's unit (lx for a lamp).
    pub sensor_offset_lx: f64,
}

/// A fleet in one field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetConfig {
    /// Short name.
    pub name: String,
    /// One line for listings.
    #[serde(default)]
    pub description: String,
    /// The scenario every robot runs (controller, field, sensor); its field is the shared
    /// one and its robot start is replaced by each robot's.
    pub preset: String,
    /// Run length; default: the preset's.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Seeds each robot's sensor noise, latencies and drawn errors (with its id).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// The robots.
    pub robots: Vec<RobotStart>,
    /// What the simulator gets wrong on purpose; default: nothing.
    #[serde(default)]
    pub sim_error: SimError,
}

fn finite(field: String, value: f64) -> Result<(), InvalidValue> {
    if value.is_finite() { Ok(()) } else { Err(InvalidValue::new(&field, value, "must be finite")) }
}

fn within(field: String, value: f64, max: f64, range: &'static str) -> Result<(), InvalidValue> {
    finite(field.clone(), value)?;
    if (0.0..=max).contains(&value) {
        Ok(())
    } else {
        Err(InvalidValue::new(&field, value, format!("must be in {range}")))
    }
}

impl FleetConfig {
    /// Parses and validates a fleet file (the Burger's sensor offset for sensor-referenced
    /// starts).
    ///
    /// # Errors
    /// Not a fleet file, or a rule broken (the error names the key).
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let config: FleetConfig = parse_config("fleet", text)?;
        config.validate(SENSOR_OFFSET_M)?;
        Ok(config)
    }

    /// Checks every rule: at least one robot; ids 1-65535 and unique; finite positions;
    /// headings within +-360 degrees; no two bodies overlapping at the start; error
    /// magnitudes non-negative and plausible; a positive duration.
    ///
    /// # Errors
    /// The first rule broken, naming its key.
    pub fn validate(&self, sensor_offset_m: f64) -> Result<(), ConfigError> {
        if let Some(d) = self.duration_s {
            finite("duration_s".into(), d)?;
            if d <= 0.0 {
                return Err(InvalidValue::new("duration_s", d, "must be positive").into());
            }
        }
        if self.robots.is_empty() {
            return Err(InvalidValue::new("robots", "[]", "must have at least one entry").into());
        }
        for (i, r) in self.robots.iter().enumerate() {
            let key = |k: &str| format!("robots[{i}].{k}");
            if r.id == 0 {
                return Err(InvalidValue::new(&key("id"), 0, "must be 1-65535").into());
            }
            if let Some(j) = self.robots[..i].iter().position(|o| o.id == r.id) {
                return Err(InvalidValue::new(&key("id"), r.id, format!("is already the id of `robots[{j}]`")).into());
            }
            finite(key("x_m"), r.x_m)?;
            finite(key("y_m"), r.y_m)?;
            finite(key("heading_deg"), r.heading_deg)?;
            if r.heading_deg.abs() > 360.0 {
                return Err(InvalidValue::new(&key("heading_deg"), r.heading_deg, "must be in [-360, 360]").into());
            }
            let pose = r.axle_pose(sensor_offset_m);
            for (j, o) in self.robots[..i].iter().enumerate() {
                if let Some((distance_m, min_m)) = bodies_overlap(&pose, &o.axle_pose(sensor_offset_m)) {
                    let robot = format!("robots[{i}]");
                    let message = format!(
                        "`{robot}` overlaps `robots[{j}]`: bodies {distance_m:.3} m apart, at least {min_m:.3} m needed"
                    );
                    return Err(ConfigError::rule(&robot, message));
                }
            }
        }
        let e = &self.sim_error;
        within("sim_error.wheel_radius".into(), e.wheel_radius, MAX_WHEEL_RADIUS_ERROR, "[0, 0.2]")?;
        within("sim_error.start_heading_rad".into(), e.start_heading_rad, MAX_START_HEADING_ERROR_RAD, "[0, 0.5]")?;
        within("sim_error.start_position_m".into(), e.start_position_m, MAX_START_POSITION_ERROR_M, "[0, 1]")?;
        within("sim_error.sensor_gain".into(), e.sensor_gain, MAX_SENSOR_GAIN_ERROR, "[0, 0.5]")?;
        within("sim_error.sensor_offset_lx".into(), e.sensor_offset_lx, MAX_SENSOR_OFFSET_LX, "[0, 1000]")?;
        Ok(())
    }
}
