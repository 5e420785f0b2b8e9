//! The world a preset describes, as the simulator builds it: the preset's `[world]` as it is
//! (the TB3 starts with its sensor point at the preset's start), with the noise seed and the
//! start heading optionally replaced.

use lightseek_sim::{Preset, PresetError};
use lightseek_world::{InvalidValue, PlantConfig, Tb3PlantParams, World};

/// Why the preset cannot drive the simulator.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The preset cannot be loaded or is invalid.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// The preset's robot is not a TB3 (the fake devices need wheels).
    #[error("preset {name}: world.plant.kind must be `tb3` for tb3-sim")]
    NotTb3 {
        /// The preset's name.
        name: String,
    },
    /// The world cannot be built.
    #[error("preset {name}: {source}")]
    World {
        /// The preset's name.
        name: String,
        /// The world's validation error, key under `world`.
        source: InvalidValue,
    },
}

/// The built world and what the devices need to know about it.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The world at t = 0.
    pub world: World,
    /// The TB3's physical parameters.
    pub params: Tb3PlantParams,
    /// Sensor sample rate (the fake sensor's banner and line rate).
    pub sensor_rate_hz: f64,
    /// Seed for the simulator's own randomness (garbage bytes).
    pub seed: u64,
}

/// Loads `preset` and builds its world; `seed` replaces the sensor noise seed and
/// `heading_rad` the start heading (the sensor point stays at the start).
pub fn build(preset: &str, seed: Option<u64>, heading_rad: Option<f64>) -> Result<Scenario, ScenarioError> {
    let mut preset = Preset::load(preset)?;
    let PlantConfig::Tb3 { params, .. } = preset.world.plant else {
        return Err(ScenarioError::NotTb3 { name: preset.name });
    };
    if let Some(seed) = seed {
        preset.set_seed(seed);
    }
    if let Some(h) = heading_rad {
        preset.set_heading_rad(h);
    }
    let world = World::new(&preset.world)
        .map_err(|source| ScenarioError::World { name: preset.name.clone(), source: source.within("world") })?;
    let sensor = preset.world.sensor;
    Ok(Scenario { world, params, sensor_rate_hz: 1.0 / sensor.period_s, seed: sensor.seed })
}
