//! The check of a preset: its `[controller]` only, the part lightseekd reads (other tables are
//! ignored, unknown keys inside `[controller]` refused). The simulated world's tables are the
//! lab's to read: `lightseek-lab simulate --preset FILE` validates the whole preset.

use anyhow::{Result, anyhow};

/// Checks the `[controller]` table of the preset `text`; `origin` names it in messages.
pub(crate) fn check(origin: &str, text: &str) -> Result<String> {
    // The error's message already carries its source: as text, so the chain is not repeated.
    let cfg = lightseek_control::presets::parse_controller(origin, text).map_err(|e| anyhow!("{e}"))?;
    let valid = cfg.validate().map_err(|e| anyhow!("{origin}: {e}"))?;
    let drive = if valid.drive().is_holonomic() { "holonomic" } else { "diff-drive" };
    Ok(format!(
        "preset's [controller] ({drive}, dt {} s, sensor period {} s; its world is checked by lightseek-lab simulate)",
        valid.dt_s(),
        valid.sample_period_s()
    ))
}
