//! `[rt]`: what a process asks of the OS (SCHED_FIFO, mlockall, CPU affinity), as data with its
//! rule; applying it is the runtime's (`lightseek_runtime::rt::apply`).

use serde::{Deserialize, Serialize};

use crate::ConfigError;

/// `rt.fifo_priority`: a SCHED_FIFO priority, 1..=99, checked as it is read (a file's value
/// by `#[serde(try_from)]`, a flag's by [`RtSettings::check`]: the same rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct FifoPriority(u8);

impl FifoPriority {
    /// The rule's words.
    pub const RULE: &'static str = "must be within 1..=99";

    /// The priority.
    pub fn get(self) -> u8 {
        self.0
    }
}

impl TryFrom<u8> for FifoPriority {
    type Error = String;
    fn try_from(p: u8) -> Result<Self, String> {
        if (1..=99).contains(&p) { Ok(FifoPriority(p)) } else { Err(format!("{p}: {}", FifoPriority::RULE)) }
    }
}

impl From<FifoPriority> for u8 {
    fn from(p: FifoPriority) -> u8 {
        p.0
    }
}

/// `fifo_priority` read through [`FifoPriority`], kept a plain `u8` for the callers.
fn fifo_priority<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<u8>, D::Error> {
    Option::<FifoPriority>::deserialize(d).map(|p| p.map(FifoPriority::get))
}

/// What to ask of the OS.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RtSettings {
    /// SCHED_FIFO priority 1..=99 ([`FifoPriority`]: refused as it is read); `None` keeps the
    /// normal scheduler.
    #[serde(deserialize_with = "fifo_priority")]
    pub fifo_priority: Option<u8>,
    /// Lock all pages in memory so a page fault never stalls the loop.
    pub mlockall: bool,
    /// Pin the process to this CPU.
    pub cpu: Option<usize>,
}

impl RtSettings {
    /// The one rule of `[rt]`, for values set after reading (a flag): `fifo_priority` a
    /// [`FifoPriority`] (the error names `rt.fifo_priority`).
    pub fn check(&self) -> Result<(), ConfigError> {
        match self.fifo_priority.map(FifoPriority::try_from) {
            Some(Err(_)) => Err(ConfigError::invalid(
                "rt.fifo_priority",
                self.fifo_priority.unwrap_or_default(),
                FifoPriority::RULE,
            )),
            _ => Ok(()),
        }
    }

    /// True when nothing is asked of the OS.
    pub fn is_none(&self) -> bool {
        *self == RtSettings::default()
    }
}
