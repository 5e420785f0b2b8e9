//! `[bus]`: the same section in every process's config.

use serde::{Deserialize, Serialize};

use crate::{BusPrefix, ConfigError, DEFAULT_PREFIX};

/// The stack's iceoryx2 service-name prefix (processes talk only within one prefix;
/// docs/bus.md). Kept a string so a flag can override it after reading; [`Self::checked_prefix`] is
/// its one check.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BusSection {
    /// Service-name prefix.
    pub prefix: String,
}

impl BusSection {
    /// The prefix, checked by [`crate::validate_prefix`] (the error names `bus.prefix`).
    pub fn checked_prefix(&self) -> Result<BusPrefix, ConfigError> {
        BusPrefix::new(&self.prefix)
            .map_err(|e| ConfigError::invalid("bus.prefix", format!("{:?}", self.prefix), e.to_string()))
    }
}

impl Default for BusSection {
    fn default() -> Self {
        BusSection { prefix: DEFAULT_PREFIX.to_owned() }
    }
}
