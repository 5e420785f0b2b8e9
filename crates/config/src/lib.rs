//! lightseek's one config layer, pure (no I/O, no clock, no bus), so the control law's crates,
//! the daemon's validation and the fuzz targets share it without linking a transport.
//!
//! Every config error is a [`ConfigError`] that names the dotted TOML key; a value that breaks
//! a rule is an [`InvalidValue`] (the pure crates' `validate()` return it). The keys every
//! process's config shares are declared here once, each with its one rule: `log_level`
//! ([`LogLevel`]), `[bus]` ([`BusSection`], [`BusPrefix`]) and `[rt]` ([`RtSettings`]). They are
//! fields of each process's config rather than one `#[serde(flatten)]`ed struct: serde's
//! flatten does not combine with `deny_unknown_fields` and loses toml's line numbers.
//!
//! Feature `parse` (default): [`parse_config`], TOML text to a config type. A crate that only
//! validates (the control law's `lightseek-core`) leaves it off and does not build the parser.

pub mod bus;
pub mod error;
pub mod log_level;
pub mod number;
#[cfg(feature = "parse")]
pub mod parse;
pub mod prefix;
pub mod rt;

pub use bus::BusSection;
pub use error::{ConfigError, InvalidValue};
pub use log_level::{LOG_LEVELS, LogLevel, LogLevelError};
pub use number::{NonNegative, Positive, positive};
#[cfg(feature = "parse")]
pub use parse::parse_config;
pub use prefix::{BusPrefix, DEFAULT_PREFIX, MAX_PREFIX_LEN, PrefixError, validate_prefix};
pub use rt::{FifoPriority, RtSettings};
