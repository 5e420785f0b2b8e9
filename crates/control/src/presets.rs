//! The shipped presets (`presets/*.toml` at the repository root, compiled in so every binary
//! works from any directory) and the loader that takes only their `[controller]` section.
//!
//! A preset is a controller plus a world; the controller is all `lightseekd` needs, so this
//! loader ignores every other top-level table. Reading a preset file (a path instead of a
//! built-in name) is the crate's one piece of I/O, done once at configuration time.

use std::path::Path;

use serde::Deserialize;

use crate::config::ControllerConfig;

/// Shipped presets, by name.
pub const BUILTIN: &[(&str, &str)] = &[
    ("seed-sim", include_str!("../../../presets/seed-sim.toml")),
    ("seed-exp1", include_str!("../../../presets/seed-exp1.toml")),
    ("seed-light", include_str!("../../../presets/seed-light.toml")),
    ("seed-moving", include_str!("../../../presets/seed-moving.toml")),
    ("tb3", include_str!("../../../presets/tb3.toml")),
    ("tb3-moving", include_str!("../../../presets/tb3-moving.toml")),
];

/// The text of a shipped preset.
pub fn builtin(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The shipped presets' names, in [`BUILTIN`] order.
pub fn builtin_names() -> impl ExactSizeIterator<Item = &'static str> + Clone {
    BUILTIN.iter().map(|(n, _)| *n)
}

fn joined_builtin_names() -> String {
    builtin_names().collect::<Vec<_>>().join(", ")
}

/// Why a preset's controller could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum PresetError {
    /// Neither a built-in name nor a file.
    #[error("unknown preset `{name}` (built-in: {names}); or give a path to a .toml file", names = joined_builtin_names())]
    Unknown {
        /// What was asked for.
        name: String,
    },
    /// The file exists (or looks like one) but cannot be read.
    #[error("cannot read preset file {path}: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not TOML, no `[controller]`, or a wrong or unknown key inside it (toml's message names
    /// it and its line). Read with toml directly, not `lightseek_config::parse_config`: the
    /// dotted-path wrapper doubles the deserializer's code for the controller's many tables,
    /// ~260 KB of lightseekd's text and ~0.2 MB of its RSS (docs/benchmarks.md).
    #[error("preset {origin}: {source}")]
    Parse {
        /// The preset's name or path.
        origin: String,
        /// The parser's message, with the key and line.
        source: Box<toml::de::Error>,
    },
}

/// Only the `[controller]` table; other top-level keys (`[world]`, `name`, ...) are ignored.
#[derive(Deserialize)]
struct ControllerOnly {
    controller: ControllerConfig,
}

/// Where a preset's text comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PresetSource<'a> {
    /// A shipped preset.
    Builtin {
        /// Its name.
        name: &'a str,
        /// Its text.
        text: &'static str,
    },
    /// A file to read.
    File(&'a Path),
}

/// Resolves a preset name or path: a built-in name wins; otherwise a path that ends in
/// `.toml` or exists.
pub fn resolve(name_or_path: &str) -> Result<PresetSource<'_>, PresetError> {
    if let Some(text) = builtin(name_or_path) {
        return Ok(PresetSource::Builtin { name: name_or_path, text });
    }
    let path = Path::new(name_or_path);
    if path.extension().is_some_and(|e| e == "toml") || path.exists() {
        return Ok(PresetSource::File(path));
    }
    Err(PresetError::Unknown { name: name_or_path.to_owned() })
}

/// The text of a preset by name or path (reads the file for a path).
pub fn load_text(name_or_path: &str) -> Result<std::borrow::Cow<'static, str>, PresetError> {
    match resolve(name_or_path)? {
        PresetSource::Builtin { text, .. } => Ok(text.into()),
        PresetSource::File(path) => std::fs::read_to_string(path)
            .map(Into::into)
            .map_err(|source| PresetError::Read { path: name_or_path.to_owned(), source }),
    }
}

/// The `[controller]` of a preset (name or path), or of a file that has only `[controller]`.
/// Not validated: apply overrides, then [`ControllerConfig::validate`].
pub fn load_controller(name_or_path: &str) -> Result<ControllerConfig, PresetError> {
    parse_controller(name_or_path, &load_text(name_or_path)?)
}

/// The `[controller]` of a preset's text; `origin` names it in errors.
pub fn parse_controller(origin: &str, text: &str) -> Result<ControllerConfig, PresetError> {
    toml::from_str::<ControllerOnly>(text)
        .map(|c| c.controller)
        .map_err(|e| PresetError::Parse { origin: origin.to_owned(), source: Box::new(e) })
}
