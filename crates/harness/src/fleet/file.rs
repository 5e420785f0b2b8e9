//! Fleet files by name (the built-in `presets/fleet/*.toml`) or by path.

use std::path::Path;

use lightseek_config::ConfigError;
use lightseek_world::fleet::FleetConfig;

/// The built-in fleet files: name and text.
pub const BUILT_IN: [(&str, &str); 2] = [
    ("line-3", include_str!("../../../../presets/fleet/line-3.toml")),
    ("triangle-3", include_str!("../../../../presets/fleet/triangle-3.toml")),
];

/// Why a fleet file could not be had.
#[derive(Debug, thiserror::Error)]
pub enum FleetFileError {
    /// Neither a built-in name nor a readable file.
    #[error("fleet `{name}`: not built in ({known}) and not readable: {source}")]
    NotFound {
        /// What was asked for.
        name: String,
        /// The built-in names.
        known: String,
        /// Why the file could not be read.
        source: std::io::Error,
    },
    /// The file broke a rule.
    #[error("fleet `{name}`: {source}")]
    Invalid {
        /// What was asked for.
        name: String,
        /// The rule.
        source: ConfigError,
    },
}

/// The built-in fleet `name`, or the file at `name`.
///
/// # Errors
/// Neither exists, or the text breaks a rule (the error names the key).
pub fn load_fleet(name: &str) -> Result<FleetConfig, FleetFileError> {
    let text = match BUILT_IN.iter().find(|(n, _)| *n == name) {
        Some((_, text)) => (*text).to_owned(),
        None => std::fs::read_to_string(Path::new(name)).map_err(|source| FleetFileError::NotFound {
            name: name.to_owned(),
            known: BUILT_IN.map(|(n, _)| n).join(", "),
            source,
        })?,
    };
    FleetConfig::from_toml_str(&text).map_err(|source| FleetFileError::Invalid { name: name.to_owned(), source })
}
