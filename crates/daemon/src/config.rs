//! lightseekd's configuration as written: the TOML file, then the command-line flags over it
//! ([`DaemonConfig::apply_cli`]). [`DaemonConfig::validate`](crate::valid) turns it into the
//! [`ValidDaemonConfig`](crate::valid::ValidDaemonConfig) the loop runs on.
//!
//! The controller comes either from a preset (`preset = "tb3"`, the default) or from a
//! `[controller]` table in this file, never both. The daemon-level keys `design`,
//! `sample_timeout_ms` and `frozen_timeout_ms` override the controller's values when given.
//! The loop period has one source: `rate_hz` when given, else the controller's `dt_s`; an
//! inline `[controller]` whose `dt_s` disagrees with `rate_hz` is an error naming both
//! ([`crate::valid`]).

use std::path::PathBuf;

use lightseek_config::{BusPrefix, BusSection, LogLevel, NonNegative, Positive, RtSettings};
use lightseek_control::ControllerConfig;
use lightseek_core::Design;
use serde::{Deserialize, Serialize};

/// The preset used when the file names neither a preset nor a `[controller]`.
pub const DEFAULT_PRESET: &str = "tb3";

/// The operating mode the daemon starts in (`start_mode`; docs/operating.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum StartMode {
    /// Wheels zero until a start request: a robot that boots never drives off unattended.
    #[default]
    Paused,
    /// Seek at once, as the user who chose it (the demo, the harness's missions, the tests).
    Seeking,
}

/// The whole file. Every key is optional.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DaemonConfig {
    /// Controller preset: a built-in name (`tb3`, ...) or a path to a preset TOML file (or to
    /// a file with only `[controller]`). Only its `[controller]` is used. Default
    /// [`DEFAULT_PRESET`] when `controller` is absent too; an error when both are given.
    pub preset: Option<String>,
    /// Overrides the controller's `esc.design`.
    pub design: Option<Design>,
    /// Tick rate, 1..=1000 Hz. Absent (the default), the loop runs at the controller's `dt_s`
    /// (the tb3 preset's 0.01 s: 100 Hz). Given, it runs a preset at this rate instead of the
    /// one it was tuned at; with an inline `[controller]`, its `dt_s` must agree.
    pub rate_hz: Option<f64>,
    /// The mode at start: `paused` (the default: wheels zero until `lightseek seek start`) or
    /// `seeking`.
    pub start_mode: StartMode,
    /// Overrides the controller's `sample_timeout_s`: stop the robot when no new light sample
    /// arrived for this long.
    pub sample_timeout_ms: Option<Positive>,
    /// Overrides the controller's `frozen_timeout_s`: stop the robot when the light value has
    /// not changed at all for this long (a frozen sensor); 0 turns the check off.
    pub frozen_timeout_ms: Option<NonNegative>,
    /// Tracing filter (`RUST_LOG` wins), checked as it is read ([`LogLevel`]).
    pub log_level: LogLevel,
    /// The bus.
    pub bus: BusSection,
    /// Real-time settings (SCHED_FIFO, mlockall, CPU pinning).
    pub rt: RtSettings,
    /// The controller's keys in this file, instead of a preset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerConfig>,
}

impl Default for DaemonConfig {
    fn default() -> Self {
        DaemonConfig {
            preset: None,
            design: None,
            rate_hz: None,
            start_mode: StartMode::Paused,
            sample_timeout_ms: None,
            frozen_timeout_ms: None,
            log_level: LogLevel::default(),
            bus: BusSection::default(),
            rt: RtSettings::default(),
            controller: None,
        }
    }
}

#[cfg(feature = "process")]
impl lightseek_runtime::config::CommonSection for DaemonConfig {
    /// lightseekd applies its `[rt]` itself, once its ports are open, and logs what it got.
    fn skeleton_rt(&self) -> Option<RtSettings> {
        None
    }
}

/// Command-line flags; each overrides the file's value.
#[derive(Debug, Clone, clap::Parser)]
#[command(name = "lightseekd", version, about = "lightseek control daemon: ESC + GEKF at a fixed period")]
pub struct Cli {
    /// TOML configuration file.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Controller preset name or path (replaces the file's `preset` or `[controller]`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Controller design: gekf, classic or decay (overrides `design`).
    #[arg(long)]
    pub design: Option<Design>,
    /// Tick rate in Hz, 1..=1000 (overrides `rate_hz`; an inline `[controller]`'s `dt_s` must agree).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// The mode at start: paused or seeking (overrides `start_mode`).
    #[arg(long, value_enum)]
    pub start_mode: Option<StartMode>,
    /// Stale-input timeout in ms, finite and > 0 (overrides `sample_timeout_ms`).
    #[arg(long)]
    pub sample_timeout_ms: Option<Positive>,
    /// Bus service prefix (overrides `bus.prefix`).
    #[arg(long)]
    pub prefix: Option<BusPrefix>,
    /// SCHED_FIFO priority 1..=99 (overrides `rt.fifo_priority`).
    #[arg(long)]
    pub fifo_priority: Option<u8>,
    /// Lock memory (overrides `rt.mlockall`).
    #[arg(long)]
    pub mlockall: bool,
    /// Pin to this CPU (overrides `rt.cpu`).
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Log filter, e.g. info or debug (overrides `log_level`; RUST_LOG wins over both).
    #[arg(long)]
    pub log_level: Option<LogLevel>,
}

impl DaemonConfig {
    /// Writes each flag that was given over the key it overrides. `--preset` replaces the
    /// file's controller source, whether that was `preset` or `[controller]`.
    pub fn apply_cli(&mut self, cli: &Cli) {
        if let Some(p) = &cli.preset {
            self.preset = Some(p.clone());
            self.controller = None;
        }
        if cli.design.is_some() {
            self.design = cli.design;
        }
        if cli.rate_hz.is_some() {
            self.rate_hz = cli.rate_hz;
        }
        if let Some(m) = cli.start_mode {
            self.start_mode = m;
        }
        if cli.sample_timeout_ms.is_some() {
            self.sample_timeout_ms = cli.sample_timeout_ms;
        }
        if let Some(p) = &cli.prefix {
            self.bus.prefix.clone_from(p);
        }
        if cli.fifo_priority.is_some() {
            self.rt.fifo_priority = cli.fifo_priority;
        }
        self.rt.mlockall |= cli.mlockall;
        if cli.cpu.is_some() {
            self.rt.cpu = cli.cpu;
        }
        if let Some(l) = &cli.log_level {
            self.log_level.clone_from(l);
        }
    }
}
