//! `[bus]`: the same section in every process's config.

use serde::{Deserialize, Serialize};

use crate::BusPrefix;

/// The stack's iceoryx2 service-name prefix (processes talk only within one prefix;
/// docs/bus.md). A [`BusPrefix`], so a bad `bus.prefix` is refused as the file is read (named
/// by its dotted path) and a `--prefix` flag as it is parsed.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BusSection {
    /// Service-name prefix.
    pub prefix: BusPrefix,
}
