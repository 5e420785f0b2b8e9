//! The simulated world of lightseek: light fields, robot plants and a light sensor model.
//!
//! Pure and deterministic: no I/O, threads or wall clock; the only randomness is the
//! sensor's seeded noise stream. Used by the offline simulator (hundreds of thousands of
//! steps per run, so a step allocates nothing) and by the fake-device emulators.

pub mod drift;
pub mod field;
pub mod fleet;
pub mod plant;
pub mod sensor;
pub mod validate;
pub mod world;

pub use drift::AmbientDrift;
pub use field::{Field, InverseSquareField, QuadraticField, SourcePath, Waypoint, WaypointMode};
pub use lightseek_tb3::Pose;
pub use plant::{HolonomicPoint, Tb3Plant, Tb3PlantParams, axle_pose_for_sensor_at, sensor_point_of};
pub use sensor::{
    BH1750_LOW_RES_STEP_LX, DEFAULT_DRIFT_TAU_S, LightSensor, LightSensorModel, PENDING_CAPACITY, SensorReading,
};
pub use validate::InvalidValue;
pub use world::{
    DEFAULT_DT_S, GroundTruth, Plant, PlantCommand, PlantConfig, PoseReference, StepError, World, WorldConfig,
};
