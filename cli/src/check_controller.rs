//! The robot's check of a preset: its `[controller]` only, the part lightseekd reads. The
//! laptop's build checks the whole preset, simulated world included (`lightseek_sim`).

use anyhow::{Result, bail};

/// Checks the `[controller]` table of the preset `text`; `origin` names it in messages.
pub fn check(origin: &str, _text: &str) -> Result<String> {
    bail!("{origin}: this build cannot check a preset yet (pending lightseek-control's loader)")
}
