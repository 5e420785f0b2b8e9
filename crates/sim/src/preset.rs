//! Presets: a controller config plus a world, in one TOML file.
//!
//! `[controller]` is [`lightseek_control::ControllerConfig`], exactly what `lightseekd` reads;
//! `[world]` is [`lightseek_world::WorldConfig`] (plant, field, sensor, physics step). The rest
//! says how long to run, what counts as converged, and which motor path's command resolution
//! the wheels see. The shipped presets (`presets/` at the repository root) are compiled into
//! `lightseek-control`; a path to another TOML file works too.

use lightseek_control::{ControllerConfig, DriveConfig, ValidControllerConfig};
use lightseek_tb3::MotorKind;
use lightseek_world::{InvalidValue, PlantConfig, WorldConfig};
use serde::{Deserialize, Serialize};

/// One scenario: the controller the robot would run and the world it runs in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// Short name, used in summaries and file names.
    pub name: String,
    /// One line for a person.
    #[serde(default)]
    pub description: String,
    /// Simulated seconds per run.
    pub duration_s: f64,
    /// "Converged" means within this distance of the source, for good.
    #[serde(default = "default_radius")]
    pub converge_radius_m: f64,
    /// The motor path whose command encoding the wheels see (OpenCR: 0.01 m/s and 0.01 rad/s;
    /// XL430: 0.229 rpm); none means the wheels get the command exactly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motor: Option<MotorKind>,
    /// The controller, as `lightseekd` would run it.
    pub controller: ControllerConfig,
    /// The simulated world.
    pub world: WorldConfig,
}

fn default_radius() -> f64 {
    0.1
}

/// Why a preset could not be used.
#[derive(Debug, thiserror::Error)]
pub enum PresetError {
    /// Not a built-in name, or its file cannot be read.
    #[error(transparent)]
    Source(#[from] lightseek_control::PresetError),
    /// Not TOML, a missing table, or an unknown key (toml's message names it and its line).
    /// Read with toml directly, not `lightseek_config::parse_config`: the dotted-path wrapper
    /// doubles the deserializer's code for a preset's many tables (see lightseek_control::PresetError).
    #[error("preset {name}: {source}")]
    Parse {
        /// The preset's name or path.
        name: String,
        /// The parser's message, with the key and line.
        source: Box<toml::de::Error>,
    },
    /// A `[controller]` value breaks a rule (the source names the dotted key).
    #[error("preset {name}: {source}")]
    Controller {
        /// The preset's name.
        name: String,
        /// The controller's own validation error.
        source: InvalidValue,
    },
    /// The run itself failed (a process's configuration refused, an emulator fault).
    #[error("preset {name}: the run failed: {message}")]
    Run {
        /// The preset's name.
        name: String,
        /// What failed.
        message: String,
    },
    /// A world or run value breaks a rule, or the parts do not fit together.
    #[error("preset {name}: {key}: {message}")]
    Invalid {
        /// The preset's name.
        name: String,
        /// The dotted key from the file's root (`world.sensor.period_s`).
        key: String,
        /// The rule it broke.
        message: String,
    },
}

impl Preset {
    /// A built-in preset by name, or a TOML file by path.
    pub fn load(name_or_path: &str) -> Result<Preset, PresetError> {
        let text = lightseek_control::presets::load_text(name_or_path)?;
        Preset::parse(name_or_path, &text)
    }

    /// Parses and validates; `name` is used in error messages only.
    pub fn parse(name: &str, text: &str) -> Result<Preset, PresetError> {
        let preset: Preset =
            toml::from_str(text).map_err(|e| PresetError::Parse { name: name.to_owned(), source: Box::new(e) })?;
        preset.validate()?;
        Ok(preset)
    }

    /// Every rule of every part, then how they fit together; errors name the TOML key. The
    /// validated controller is what a run ticks.
    pub fn validate(&self) -> Result<ValidControllerConfig, PresetError> {
        let controller =
            self.controller.validate().map_err(|source| PresetError::Controller { name: self.name.clone(), source })?;
        for (key, v) in [("duration_s", self.duration_s), ("converge_radius_m", self.converge_radius_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(self.invalid(key, format!("{v} must be finite and > 0")));
            }
        }
        self.world.validate().map_err(|e| self.world_error(e))?;
        let ratio = self.controller.dt_s / self.world.dt_s;
        if (ratio - ratio.round()).abs() > 1e-6 || ratio.round() < 1.0 {
            return Err(self.invalid(
                "controller.dt_s",
                format!("{} must be a whole multiple of world.dt_s = {}", self.controller.dt_s, self.world.dt_s),
            ));
        }
        match (&self.controller.drive, &self.world.plant) {
            (DriveConfig::Holonomic {}, PlantConfig::Holonomic { .. }) => {
                if self.motor.is_some() {
                    return Err(self.invalid("motor", "the holonomic point has no motors: leave it out".into()));
                }
            }
            (DriveConfig::DiffDrive { .. }, PlantConfig::Tb3 { .. }) => {}
            (DriveConfig::Holonomic {}, _) => {
                return Err(self.invalid(
                    "controller.drive.kind",
                    "a holonomic drive needs world.plant.kind = \"holonomic\"".into(),
                ));
            }
            (DriveConfig::DiffDrive { .. }, _) => {
                return Err(
                    self.invalid("controller.drive.kind", "a diff-drive needs world.plant.kind = \"tb3\"".into())
                );
            }
        }
        Ok(controller)
    }

    /// An invalid value at `key` of this preset.
    pub fn invalid(&self, key: &str, message: String) -> PresetError {
        PresetError::Invalid { name: self.name.clone(), key: key.to_owned(), message }
    }

    /// A world model's validation error, its key placed under `world`.
    pub fn world_error(&self, e: InvalidValue) -> PresetError {
        let e = e.within("world");
        self.invalid(e.key(), e.to_string())
    }

    /// Replaces the noise seed of the world's sensor (sweeps and tb3-sim vary it).
    pub fn set_seed(&mut self, seed: u64) {
        self.world.sensor.seed = seed;
    }

    /// Replaces the TB3's true start heading, turning it about its start point (sweeps and
    /// tb3-sim vary it); no effect on the point robot.
    pub fn set_heading_rad(&mut self, heading_rad: f64) {
        self.world.plant.set_heading_rad(heading_rad);
    }

    /// Serialises back to TOML (for `sweep`, which writes the preset it found).
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string_pretty(self)
    }
}

#[cfg(test)]
mod tests {
    use lightseek_world::LightSensorModel;

    use super::Preset;

    #[test]
    fn the_tb3_presets_sense_through_the_bh1750_low_res_model() {
        for name in ["tb3", "tb3-moving"] {
            let p = Preset::load(name).unwrap();
            assert_eq!(p.world.sensor, LightSensorModel::bh1750_low_res(1), "{name}");
        }
        // The seed's presets keep their ideal (seed-light: 1 % relative) sensors.
        let s = Preset::load("seed-sim").unwrap();
        assert_eq!(s.world.sensor, LightSensorModel::ideal(0.01));
    }
}
