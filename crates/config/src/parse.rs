//! TOML text to a config type, with the dotted key of a value that does not deserialize.

use serde::de::DeserializeOwned;

use crate::ConfigError;

/// Parses `text`; `origin` names it in errors, with the dotted key of a value that does not
/// deserialize. `T` should use `#[serde(default, deny_unknown_fields)]` so a typo is an error
/// naming the key.
pub fn parse_config<T: DeserializeOwned>(origin: &str, text: &str) -> Result<T, ConfigError> {
    let parse_error = |key: String, error: toml::de::Error| ConfigError::Parse {
        path: origin.to_owned(),
        key,
        error: Box::new(error),
    };
    let de = toml::Deserializer::parse(text).map_err(|e| parse_error(String::new(), e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        parse_error(key, e.into_inner())
    })
}
