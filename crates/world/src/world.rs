//! A complete simulated world: field + plant + sensor stepped on a fixed physics clock.
//!
//! It records nothing: callers read [`World::ground_truth`] when they want to, so the
//! offline simulator and the fake devices decide their own logging rate.

use lightseek_tb3::Pose;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::field::Field;
use crate::plant::{HolonomicPoint, Tb3Plant, Tb3PlantParams, axle_pose_for_sensor_at, validate_pose};
use crate::sensor::{LightSensor, LightSensorModel, SensorReading};
use crate::validate::{InvalidValue, positive};

/// Default physics step: 1 kHz.
pub const DEFAULT_DT_S: f64 = 0.001;

fn default_dt_s() -> f64 {
    DEFAULT_DT_S
}

/// Which point of the robot a start position names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PoseReference {
    /// The wheel-axle midpoint, which the plant integrates.
    #[default]
    Axle,
    /// The light sensor, `params.sensor_offset_m` ahead of the axle: presets start there, so
    /// a changed heading turns the robot about the point whose distance to the lamp matters.
    Sensor,
}

/// Which robot lives in the world, and where it starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PlantConfig {
    /// The seed's point robot; the sensor is the point itself.
    Holonomic {
        /// Start position along x.
        x_m: f64,
        /// Start position along y.
        y_m: f64,
    },
    /// The TurtleBot3 Burger; (`x_m`, `y_m`) is the start of the point `reference` names
    /// (the axle midpoint unless said otherwise), `theta_rad` the true start heading.
    Tb3 {
        /// Start position along x of the reference point.
        x_m: f64,
        /// Start position along y of the reference point.
        y_m: f64,
        /// True start heading (the controller's odometry does not know it).
        #[serde(default)]
        theta_rad: f64,
        /// Which point (`x_m`, `y_m`) places.
        #[serde(default)]
        reference: PoseReference,
        /// Physical parameters; default: the Burger.
        #[serde(default)]
        params: Tb3PlantParams,
    },
}

impl PlantConfig {
    /// Checks the start and the physical parameters, naming the key that broke a rule.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        match self {
            PlantConfig::Holonomic { x_m, y_m } => validate_pose(&Pose::new(*x_m, *y_m, 0.0)),
            PlantConfig::Tb3 { x_m, y_m, theta_rad, params, .. } => {
                validate_pose(&Pose::new(*x_m, *y_m, *theta_rad))?;
                params.validate().map_err(|e| e.within("params"))
            }
        }
    }

    /// The axle-midpoint start pose of a TB3 (`None` for the holonomic point).
    pub fn tb3_axle_start(&self) -> Option<Pose> {
        match self {
            PlantConfig::Holonomic { .. } => None,
            PlantConfig::Tb3 { x_m, y_m, theta_rad, reference, params } => Some(match reference {
                PoseReference::Axle => Pose::new(*x_m, *y_m, *theta_rad),
                PoseReference::Sensor => axle_pose_for_sensor_at(*x_m, *y_m, *theta_rad, params.sensor_offset_m),
            }),
        }
    }

    /// Replaces the true start heading of a TB3 (the reference point stays where it is);
    /// no effect on the holonomic point, which has no heading.
    pub fn set_heading_rad(&mut self, heading_rad: f64) {
        if let PlantConfig::Tb3 { theta_rad, .. } = self {
            *theta_rad = heading_rad;
        }
    }

    /// Builds the plant at rest at its start.
    pub fn build(&self) -> Result<Plant, InvalidValue> {
        self.validate()?;
        Ok(match self {
            PlantConfig::Holonomic { x_m, y_m } => Plant::Holonomic(HolonomicPoint::new(*x_m, *y_m)),
            PlantConfig::Tb3 { params, .. } => {
                let axle = self.tb3_axle_start().unwrap_or_default();
                Plant::Tb3(Tb3Plant::new(*params, axle)?)
            }
        })
    }
}

/// Everything needed to build a [`World`]; a preset's `[world]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// Physics step.
    #[serde(default = "default_dt_s")]
    pub dt_s: f64,
    /// The light field the robot climbs.
    pub field: Field,
    /// The robot and where it starts.
    pub plant: PlantConfig,
    /// What the controller gets to see of the field; default: an ideal 100 Hz sensor.
    #[serde(default)]
    pub sensor: LightSensorModel,
}

impl WorldConfig {
    /// Validates every part; errors carry the full key (`field.kx`, `sensor.period_s`).
    pub fn validate(&self) -> Result<(), InvalidValue> {
        positive("dt_s", self.dt_s)?;
        self.field.validate().map_err(|e| e.within("field"))?;
        self.plant.validate().map_err(|e| e.within("plant"))?;
        self.sensor.validate().map_err(|e| e.within("sensor"))?;
        // A sensor faster than the physics clock would silently lose samples.
        if self.sensor.period_s + 1e-12 < self.dt_s {
            return Err(InvalidValue::new(
                "sensor.period_s",
                self.sensor.period_s,
                format!("must be at least {} (dt_s, one sample per physics step at most)", self.dt_s),
            ));
        }
        Ok(())
    }
}

/// The robot being simulated.
#[derive(Debug, Clone, PartialEq)]
pub enum Plant {
    /// The seed's point robot.
    Holonomic(HolonomicPoint),
    /// The TurtleBot3 Burger.
    Tb3(Tb3Plant),
}

/// A command for one physics step; its kind must match the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantCommand {
    /// Planar velocity of the holonomic point.
    Velocity {
        /// Velocity along x.
        ux_mps: f64,
        /// Velocity along y.
        uy_mps: f64,
    },
    /// Wheel speed commands of the differential drive.
    Wheels {
        /// Left wheel, forward sense.
        left_radps: f64,
        /// Right wheel, forward sense.
        right_radps: f64,
    },
}

/// Why a step was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum StepError {
    /// A velocity command for the TB3 or a wheel command for the point.
    #[error("a {command} command cannot drive a {plant} plant")]
    CommandMismatch {
        /// The plant's kind.
        plant: &'static str,
        /// The command's kind.
        command: &'static str,
    },
}

impl Plant {
    fn kind(&self) -> &'static str {
        match self {
            Plant::Holonomic(_) => "holonomic",
            Plant::Tb3(_) => "tb3",
        }
    }

    fn check(&self, cmd: &PlantCommand) -> Result<(), StepError> {
        match (self, cmd) {
            (Plant::Holonomic(_), PlantCommand::Velocity { .. }) | (Plant::Tb3(_), PlantCommand::Wheels { .. }) => {
                Ok(())
            }
            (_, PlantCommand::Velocity { .. }) => {
                Err(StepError::CommandMismatch { plant: self.kind(), command: "velocity" })
            }
            (_, PlantCommand::Wheels { .. }) => {
                Err(StepError::CommandMismatch { plant: self.kind(), command: "wheels" })
            }
        }
    }

    /// Advances `dt_s` under `cmd`.
    pub fn step(&mut self, dt_s: f64, cmd: PlantCommand) -> Result<(), StepError> {
        self.check(&cmd)?;
        match (self, cmd) {
            (Plant::Holonomic(p), PlantCommand::Velocity { ux_mps, uy_mps }) => {
                p.step(dt_s, ux_mps, uy_mps);
            }
            (Plant::Tb3(p), PlantCommand::Wheels { left_radps, right_radps }) => p.step(dt_s, left_radps, right_radps),
            _ => {}
        }
        Ok(())
    }

    /// Reference pose; the holonomic point has heading 0.
    pub fn pose(&self) -> Pose {
        match self {
            Plant::Holonomic(p) => {
                let q = p.position();
                Pose::new(q.x, q.y, 0.0)
            }
            Plant::Tb3(p) => p.pose(),
        }
    }

    /// Where the light sensor is.
    pub fn sensor_point(&self) -> Vector2<f64> {
        match self {
            Plant::Holonomic(p) => p.position(),
            Plant::Tb3(p) => p.sensor_point(),
        }
    }
}

/// What really happened at one instant, for judging a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    /// World time.
    pub t_s: f64,
    /// Reference pose (TB3: axle midpoint, heading wrapped).
    pub pose: Pose,
    /// Where the light sensor truly is.
    pub sensor_point: Vector2<f64>,
    /// Noise-free field value at the sensor point.
    pub true_light: f64,
    /// Where the light source is.
    pub source: Vector2<f64>,
}

/// Field, plant and sensor on one fixed-step clock starting at t = 0.
#[derive(Debug, Clone)]
pub struct World {
    dt_s: f64,
    /// Time is `steps * dt_s`, never a running sum, so it does not drift.
    steps: u64,
    field: Field,
    plant: Plant,
    sensor: LightSensor,
}

impl World {
    /// Validates `config` and builds the world at t = 0, everything at rest.
    pub fn new(config: &WorldConfig) -> Result<Self, InvalidValue> {
        config.validate()?;
        Ok(World {
            dt_s: config.dt_s,
            steps: 0,
            field: config.field.clone(),
            plant: config.plant.build().map_err(|e| e.within("plant"))?,
            sensor: LightSensor::new(config.sensor).map_err(|e| e.within("sensor"))?,
        })
    }

    /// The physics step.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// World time: steps taken times the step.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.dt_s
    }

    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The light field.
    pub fn field(&self) -> &Field {
        &self.field
    }

    /// The robot.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Mutable plant access, e.g. for a fake device to set the encoders' power-up offset.
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The light sensor and its sample clock.
    pub fn sensor(&self) -> &LightSensor {
        &self.sensor
    }

    /// Lets the sensor sample the current state and returns a reading due now, if any.
    pub fn poll_sensor(&mut self) -> Option<SensorReading> {
        let t_s = self.time_s();
        // The field is evaluated only when the sensor actually samples.
        self.sensor.poll(t_s, || self.field.value(t_s, self.plant.sensor_point()))
    }

    /// Integrates the plant over one physics step under `cmd`.
    pub fn advance(&mut self, cmd: PlantCommand) -> Result<(), StepError> {
        self.plant.step(self.dt_s, cmd)?;
        self.steps += 1;
        Ok(())
    }

    /// One tick: the sensor sees the state at the current time `t`, then the plant moves to
    /// `t + dt` under `cmd`. The returned reading is what a controller could know at `t`.
    pub fn step(&mut self, cmd: PlantCommand) -> Result<Option<SensorReading>, StepError> {
        self.plant.check(&cmd)?;
        let reading = self.poll_sensor();
        self.advance(cmd)?;
        Ok(reading)
    }

    /// The true state now.
    pub fn ground_truth(&self) -> GroundTruth {
        let t_s = self.time_s();
        let sensor_point = self.plant.sensor_point();
        GroundTruth {
            t_s,
            pose: self.plant.pose(),
            sensor_point,
            true_light: self.field.value(t_s, sensor_point),
            source: self.field.source(t_s),
        }
    }
}
