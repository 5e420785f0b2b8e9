//! The configuration loaders on arbitrary text: the daemon's config, a `[controller]` section
//! and a simulator preset (controller + world).
//! Parsing and validation must return an error, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(cfg) = lightseek_config::parse_config::<lightseek_daemon::config::DaemonConfig>("fuzz", text) {
        let _ = cfg.validate();
    }
    if let Ok(c) = lightseek_control::presets::parse_controller("fuzz", text) {
        let _ = c.validate();
    }
    if let Ok(p) = lightseek_sim::Preset::parse("fuzz", text) {
        let _ = lightseek_sim::run(&p, &lightseek_sim::RunOptions { duration_s: Some(0.05), ..Default::default() });
    }
});
