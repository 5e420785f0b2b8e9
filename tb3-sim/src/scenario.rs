//! The world a preset describes, as the simulator builds it: the preset's field, sensor
//! model and TB3 plant, started with the sensor point at the preset's start.

use lightseek_sim::{PlantConfig, Preset, PresetError};
use lightseek_world::{ConfigError, Tb3PlantParams, World, WorldConfig};

/// Physics step of the simulator: 1 kHz.
pub const DT_S: f64 = 0.001;

/// Why the preset cannot drive the simulator.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error(transparent)]
    Preset(#[from] PresetError),
    #[error("preset {name}: plant.kind must be `tb3` for tb3-sim")]
    NotTb3 { name: String },
    #[error("preset {name}: {source}")]
    World { name: String, source: ConfigError },
}

/// The built world and what the devices need to know about it.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub world: World,
    pub params: Tb3PlantParams,
    /// Sensor sample rate (the fake sensor's banner and line rate).
    pub sensor_rate_hz: f64,
    /// Seed for the simulator's own randomness (garbage bytes).
    pub seed: u64,
}

/// Loads `preset` and builds its world; `seed` replaces the sensor noise seed and
/// `heading_rad` the start heading.
pub fn build(preset: &str, seed: Option<u64>, heading_rad: Option<f64>) -> Result<Scenario, ScenarioError> {
    let preset = Preset::load(preset)?;
    let PlantConfig::Tb3 { start, heading_rad: preset_heading, params, .. } = preset.plant else {
        return Err(ScenarioError::NotTb3 { name: preset.name });
    };
    let theta = heading_rad.unwrap_or(preset_heading);
    let mut sensor = preset.sensor;
    if let Some(seed) = seed {
        sensor.seed = seed;
    }
    let config = WorldConfig {
        dt_s: DT_S,
        field: preset.field,
        plant: lightseek_world::PlantConfig::Tb3 {
            x_m: start[0],
            y_m: start[1],
            theta_rad: theta,
            reference: lightseek_world::PoseReference::Sensor,
            params,
        },
        sensor,
    };
    let world = World::new(&config).map_err(|source| ScenarioError::World { name: preset.name.clone(), source })?;
    Ok(Scenario { world, params, sensor_rate_hz: 1.0 / sensor.period_s, seed: sensor.seed })
}
