//! [`DaemonConfig::validate`]: the daemon's keys checked, the controller resolved (preset or
//! `[controller]`), the daemon-level overrides applied, the controller validated. The result,
//! [`ValidDaemonConfig`], is what `run()` takes (feature `process`); nothing else builds one.
//!
//! Which value wins, for each controller setting the daemon also has a key for:
//! - the loop period has one source: `rate_hz` when given (file or `--rate-hz`), else the
//!   controller's `dt_s` (the tb3 preset's 0.01 s: 100 Hz). `rate_hz` runs a preset at another
//!   rate than it was tuned at (the preset's `dt_s` is what the simulator ticks at); with an
//!   inline `[controller]`, both keys are in the same file and must agree to the nanosecond,
//!   else [`DaemonConfigError::LoopPeriodConflict`] names both. The controller's `dt_s` is then
//!   set to the loop period, and its `sample_period_s` raised to it if the sensor is expected
//!   faster than the loop;
//! - `sample_timeout_ms`, when given, replaces `controller.sample_timeout_s`; otherwise that
//!   key, otherwise 3 x the controller's own `sample_period_s`;
//! - `frozen_timeout_ms`, when given, replaces `controller.frozen_timeout_s` (default 1 s);
//! - `design`, when given, replaces `controller.esc.design`;
//! - a command-line flag wins over the file's key.

use lightseek_config::{BusPrefix, ConfigError, InvalidValue, LogLevel, RtSettings};
use lightseek_control::{ControllerConfig, PresetError, ValidControllerConfig, presets, seconds_to_ns};

use crate::config::{DEFAULT_PRESET, DaemonConfig, StartMode};

/// Why a daemon config is refused; every variant names the key to fix.
#[derive(Debug, thiserror::Error)]
pub enum DaemonConfigError {
    /// A daemon-level key (`rate_hz`, `preset`) or one every process shares (`bus.prefix`,
    /// `rt.fifo_priority`) breaks its rule: the one config error, naming the key.
    #[error(transparent)]
    Invalid(ConfigError),
    /// Both a preset and a `[controller]` table: which one is meant is unclear.
    #[error(
        "`preset` = {preset:?} and a `[controller]` table are both given: name a preset or write the \
         controller's keys, not both"
    )]
    BothControllerSources {
        /// The preset named.
        preset: String,
    },
    /// The preset cannot be found, read or parsed.
    #[error("`preset`: {0}")]
    Preset(#[source] PresetError),
    /// The controller (from the preset or `[controller]`) breaks a rule; the error names the
    /// `controller.*` key, or `rate_hz` when the loop period is what does not fit.
    #[error("{source_name}: {error}")]
    Controller {
        /// `preset `tb3`` or `[controller]`: where the controller came from.
        source_name: String,
        /// The rule it broke.
        error: InvalidValue,
    },
    /// `rate_hz` and the inline `[controller]`'s `dt_s` both set the loop period, and disagree.
    #[error(
        "`rate_hz` = {rate_hz} and `controller.dt_s` = {dt_s} both set the loop period and disagree \
         ({rate_hz} Hz is a period of {period_s} s): give one of them (remove `rate_hz` to run at \
         `controller.dt_s`, or write `controller.dt_s = {period_s}`)"
    )]
    LoopPeriodConflict {
        /// The rate given (file or `--rate-hz`).
        rate_hz: f64,
        /// The `[controller]` table's `dt_s`.
        dt_s: f64,
        /// `1 / rate_hz`.
        period_s: f64,
    },
    /// The controller drives a holonomic point robot; the daemon commands a TB3's wheels.
    #[error(
        "{source_name}: `controller.drive.kind` = \"holonomic\": lightseekd drives the wheels of a TB3, \
         the controller's drive must be \"diff-drive\" (a TB3 preset such as tb3 or tb3-moving)"
    )]
    NotDiffDrive {
        /// Where the controller came from.
        source_name: String,
    },
}

impl DaemonConfigError {
    /// The dotted key the error is about, for tools that point at it.
    pub fn key(&self) -> &str {
        match self {
            DaemonConfigError::Invalid(e) => e.key().unwrap_or(""),
            DaemonConfigError::BothControllerSources { .. } | DaemonConfigError::Preset(_) => "preset",
            DaemonConfigError::Controller { error, .. } => &error.key,
            DaemonConfigError::LoopPeriodConflict { .. } => "rate_hz",
            DaemonConfigError::NotDiffDrive { .. } => "controller.drive.kind",
        }
    }

    fn invalid(key: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> Self {
        DaemonConfigError::Invalid(ConfigError::invalid(key, value, rule))
    }
}

impl From<DaemonConfigError> for ConfigError {
    /// The skeleton's one config error: the key to fix and the message as written here.
    fn from(e: DaemonConfigError) -> Self {
        match e {
            DaemonConfigError::Invalid(e) => e,
            e => ConfigError::rule(e.key(), e.to_string()),
        }
    }
}

/// Where the controller came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ControllerSource {
    /// A preset, by name or path.
    Preset(String),
    /// The `[controller]` table of the daemon's file.
    Inline,
}

impl std::fmt::Display for ControllerSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControllerSource::Preset(name) => write!(f, "preset `{name}`"),
            ControllerSource::Inline => f.write_str("[controller]"),
        }
    }
}

/// A daemon config that passed [`DaemonConfig::validate`]; nothing else builds one.
#[derive(Debug, Clone)]
pub struct ValidDaemonConfig {
    controller: ValidControllerConfig,
    source: ControllerSource,
    rate_hz: f64,
    period_ns: u64,
    tuned_dt_s: Option<f64>,
    start_mode: StartMode,
    prefix: BusPrefix,
    rt: RtSettings,
    log_level: LogLevel,
}

impl ValidDaemonConfig {
    /// The controller as the loop runs it: `dt_s` is the loop period, the daemon's overrides
    /// applied.
    pub fn controller(&self) -> &ValidControllerConfig {
        &self.controller
    }

    /// Where the controller came from.
    pub fn source(&self) -> &ControllerSource {
        &self.source
    }

    /// Tick rate: `rate_hz`, else `1 / controller.dt_s` (the loop period's one source).
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Tick period, `1 / rate_hz` (else the controller's `dt_s`) rounded to the nanosecond.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// The preset's own `dt_s` when `rate_hz` runs it at another period (`None`: the loop
    /// runs at the controller's `dt_s`), so the replacement is said at start, not silent.
    pub fn tuned_dt_s(&self) -> Option<f64> {
        self.tuned_dt_s
    }

    /// The operating mode the daemon starts in.
    pub fn start_mode(&self) -> StartMode {
        self.start_mode
    }

    /// The same config starting in `mode` (the harness's missions and the tests seek at once).
    pub fn with_start_mode(mut self, mode: StartMode) -> Self {
        self.start_mode = mode;
        self
    }

    /// The bus's service-name prefix, checked by its rule as it was read (the bus's names
    /// under it are made where the bus is opened, so validating needs no transport).
    pub fn prefix(&self) -> &BusPrefix {
        &self.prefix
    }

    /// Real-time settings to apply.
    pub fn rt(&self) -> &RtSettings {
        &self.rt
    }

    /// The tracing filter to start with.
    pub fn log_level(&self) -> &str {
        self.log_level.as_str()
    }
}

impl DaemonConfig {
    /// Checks every key, resolves and validates the controller; errors name the key.
    pub fn validate(&self) -> Result<ValidDaemonConfig, DaemonConfigError> {
        if let Some(rate_hz) = self.rate_hz
            && !(rate_hz.is_finite() && (1.0..=1000.0).contains(&rate_hz))
        {
            return Err(DaemonConfigError::invalid("rate_hz", rate_hz, "must be within 1..=1000 Hz"));
        }
        // sample_timeout_ms and frozen_timeout_ms are Positive and NonNegative: checked as read.
        self.rt.check().map_err(DaemonConfigError::Invalid)?;

        let (source, controller) = self.controller_source()?;
        let source_name = source.to_string();
        let (rate_hz, period_ns) = self.loop_period(&source, &controller)?;
        let tuned_dt_s = (seconds_to_ns(controller.dt_s) != period_ns).then_some(controller.dt_s);
        let controller = self.with_overrides(controller, period_ns);
        if controller.drive.is_holonomic() {
            return Err(DaemonConfigError::NotDiffDrive { source_name });
        }
        let controller = controller.validate().map_err(|mut error| {
            if error.key == "controller.dt_s"
                && let Some(rate_hz) = self.rate_hz
            {
                // The daemon set dt_s from rate_hz: that is the key to change.
                error.key = "rate_hz".to_owned();
                error.value = format!("{rate_hz} (controller.dt_s = {})", error.value);
            }
            DaemonConfigError::Controller { source_name, error }
        })?;
        Ok(ValidDaemonConfig {
            controller,
            source,
            rate_hz,
            period_ns,
            tuned_dt_s,
            start_mode: self.start_mode,
            prefix: self.bus.prefix.clone(),
            rt: self.rt,
            log_level: self.log_level.clone(),
        })
    }

    /// The preset's controller or the inline one (default: the [`DEFAULT_PRESET`]).
    fn controller_source(&self) -> Result<(ControllerSource, ControllerConfig), DaemonConfigError> {
        match (&self.preset, &self.controller) {
            (Some(preset), Some(_)) => Err(DaemonConfigError::BothControllerSources { preset: preset.clone() }),
            (None, Some(inline)) => Ok((ControllerSource::Inline, inline.clone())),
            (Some(name), None) if name.is_empty() => {
                Err(DaemonConfigError::invalid("preset", "\"\"", "must name a preset or a file"))
            }
            (preset, None) => {
                let name = preset.as_deref().unwrap_or(DEFAULT_PRESET);
                let controller = presets::load_controller(name).map_err(DaemonConfigError::Preset)?;
                Ok((ControllerSource::Preset(name.to_owned()), controller))
            }
        }
    }

    /// The loop's rate and period from their one source: `rate_hz` when given, else the
    /// controller's `dt_s`. With an inline `[controller]` both are in this file: they must agree.
    fn loop_period(
        &self,
        source: &ControllerSource,
        controller: &ControllerConfig,
    ) -> Result<(f64, u64), DaemonConfigError> {
        let Some(rate_hz) = self.rate_hz else {
            let dt_s = controller.dt_s;
            if !(dt_s.is_finite() && (1e-3..=1.0).contains(&dt_s)) {
                let error = InvalidValue::new(
                    "controller.dt_s",
                    dt_s,
                    "the loop period (no `rate_hz` given) must be within 0.001..=1 s (1..=1000 Hz)",
                );
                return Err(DaemonConfigError::Controller { source_name: source.to_string(), error });
            }
            let period_ns = seconds_to_ns(dt_s);
            return Ok((1e9 / period_ns as f64, period_ns));
        };
        let period_ns = (1e9 / rate_hz).round() as u64;
        if *source == ControllerSource::Inline && seconds_to_ns(controller.dt_s) != period_ns {
            return Err(DaemonConfigError::LoopPeriodConflict {
                rate_hz,
                dt_s: controller.dt_s,
                period_s: 1.0 / rate_hz,
            });
        }
        Ok((rate_hz, period_ns))
    }

    /// The daemon-level keys over the controller's (see the module docs for which wins).
    fn with_overrides(&self, mut c: ControllerConfig, period_ns: u64) -> ControllerConfig {
        if let Some(d) = self.design {
            c.esc.design = d;
        }
        // The default timeout counts periods of the sensor the controller expects, before the
        // sample period is raised to the loop's.
        c.sample_timeout_s = Some(match self.sample_timeout_ms {
            Some(ms) => ms.get() * 1e-3,
            None => c.effective_sample_timeout_s(),
        });
        if let Some(ms) = self.frozen_timeout_ms {
            c.frozen_timeout_s = ms.get() * 1e-3;
        }
        // The controller's dt is the loop's period, whatever the preset was tuned at.
        c.dt_s = period_ns as f64 * 1e-9;
        c.sample_period_s = c.sample_period_s.max(c.dt_s);
        c
    }
}
