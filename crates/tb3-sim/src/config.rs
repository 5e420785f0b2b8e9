//! Command line and TOML configuration: the file gives defaults, flags override them, and the
//! merged result is checked once, with errors naming the key.

use std::path::{Path, PathBuf};

use clap::Parser;
use lightseek_config::BusPrefix;
use lightseek_runtime::ConfigError;
use lightseek_tb3::MotorKind;
use serde::Deserialize;

use crate::faults::{FaultPlan, FaultSpecError};
use crate::firmware_board::{BoardFiles, Sketch};

/// What sends the light port's bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SensorSource {
    /// `fake`: the fake sensor formats the world's readings (lightseek-emu).
    #[default]
    Fake,
    /// `firmware-bh1750` / `firmware-photodiode`: the shipped sketch on the emulated board.
    Firmware(Sketch),
}

impl SensorSource {
    /// Every source, with its name.
    pub const ALL: [(SensorSource, &'static str); 3] = [
        (SensorSource::Fake, "fake"),
        (SensorSource::Firmware(Sketch::Bh1750), "firmware-bh1750"),
        (SensorSource::Firmware(Sketch::Photodiode), "firmware-photodiode"),
    ];

    /// Parses a name of [`SensorSource::ALL`].
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(_, n)| *n == name).map(|(s, _)| *s)
    }
}

/// One simulated TB3 world exposing fake devices on pseudo-terminals.
///
/// Each port PATH becomes a symlink to a new pseudo-terminal; open it as the real serial
/// port. Runs until SIGINT/SIGTERM (or --duration), then removes the symlinks.
#[derive(Debug, Clone, Default, Parser)]
#[command(name = "tb3-sim", version)]
pub struct Cli {
    /// TOML file with the same keys as the flags (snake_case); flags override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Symlink to create for the fake light sensor ($LUX lines).
    #[arg(long, value_name = "PATH")]
    pub light_port: Option<PathBuf>,
    /// Symlink to create for the fake motor device (Dynamixel 2.0).
    #[arg(long, value_name = "PATH")]
    pub motor_port: Option<PathBuf>,
    /// Motor device to emulate: opencr (OpenCR board, id 200, heartbeat watchdog) or xl430
    /// (wheels 1 and 2 directly) [default: opencr].
    #[arg(long, value_name = "KIND")]
    pub motor: Option<MotorKind>,
    /// lightseek-sim preset (built-in name or .toml path) for field, sensor, plant and start
    /// [default: tb3].
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Bus service prefix for GroundTruth and Health [default: lightseek].
    #[arg(long, value_name = "PREFIX")]
    pub prefix: Option<BusPrefix>,
    /// Write ground-truth rows (100 Hz) to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub truth_csv: Option<PathBuf>,
    /// Write when each light line went into its pty and each wheel command came out of the
    /// motor pty to this CSV file (for `lightseek bench`).
    #[arg(long, value_name = "FILE")]
    pub timing_log: Option<PathBuf>,
    /// Seed of the sensor noise (default: the preset's).
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Start heading in radians (default: the preset's).
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    pub start_heading: Option<f64>,
    /// Faults to inject: comma-separated T:kind:DUR in seconds since start, e.g.
    /// 5:garbage:1,9:reset:0. Kinds: garbage, drop, freeze, nan, disconnect, reset (DUR may
    /// be 0), motor-crc, motor-silent, motor-wrong-id, motor-status-error.
    #[arg(long, value_name = "SPEC")]
    pub faults: Option<String>,
    /// Stop after this many seconds (default: run until SIGINT/SIGTERM).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// What sends the light lines: fake (the fake sensor), firmware-bh1750 or
    /// firmware-photodiode (the shipped sketch on an emulated Uno, firmware/sim) [default: fake].
    #[arg(long, value_name = "KIND")]
    pub sensor: Option<String>,
    /// Where scripts/build-firmware.sh put avr-board and the ELFs [default: target/firmware
    /// next to this binary].
    #[arg(long, value_name = "DIR")]
    pub firmware_dir: Option<PathBuf>,
    /// Run this ELF instead of the sketch's default build (a test build).
    #[arg(long, value_name = "FILE")]
    pub firmware_elf: Option<PathBuf>,
}

/// The TOML file: the same keys as the flags.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FileConfig {
    /// `--light-port`.
    pub light_port: Option<PathBuf>,
    /// `--motor-port`.
    pub motor_port: Option<PathBuf>,
    /// `--motor`: `opencr` or `xl430`.
    pub motor: Option<MotorKind>,
    /// `--preset`.
    pub preset: Option<String>,
    /// `--prefix`, checked as it is read ([`BusPrefix`]).
    pub prefix: Option<BusPrefix>,
    /// `--truth-csv`.
    pub truth_csv: Option<PathBuf>,
    /// `--timing-log`.
    pub timing_log: Option<PathBuf>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--start-heading` [rad].
    pub start_heading: Option<f64>,
    /// `--faults`: the SPEC.
    pub faults: Option<String>,
    /// `--duration` [s].
    pub duration: Option<f64>,
    /// `--sensor`: `fake`, `firmware-bh1750` or `firmware-photodiode`.
    pub sensor: Option<String>,
    /// `--firmware-dir`.
    pub firmware_dir: Option<PathBuf>,
    /// `--firmware-elf`.
    pub firmware_elf: Option<PathBuf>,
}

impl lightseek_runtime::config::CommonSection for FileConfig {
    /// A lab tool: no `[rt]` (the lab's stack sets the scheduler of what it starts).
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        None
    }
}

/// Everything the simulator needs, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Symlink of the light sensor's pty.
    pub light_port: PathBuf,
    /// Symlink of the motor device's pty (never the light port's).
    pub motor_port: PathBuf,
    /// The motor device emulated.
    pub motor: MotorKind,
    /// Preset name or path.
    pub preset: String,
    /// Bus service prefix.
    pub prefix: BusPrefix,
    /// Ground-truth CSV, if any.
    pub truth_csv: Option<PathBuf>,
    /// Timing log, if any.
    pub timing_log: Option<PathBuf>,
    /// Sensor noise seed replacing the preset's.
    pub seed: Option<u64>,
    /// Start heading replacing the preset's (finite).
    pub start_heading_rad: Option<f64>,
    /// The parsed `--faults` schedule.
    pub faults: FaultPlan,
    /// Run length (> 0); none runs until a signal.
    pub duration_s: Option<f64>,
    /// What sends the light lines.
    pub sensor: SensorSource,
    /// avr-board and the ELFs (used with a firmware sensor).
    pub firmware_dir: PathBuf,
    /// An ELF replacing the sketch's default build.
    pub firmware_elf: Option<PathBuf>,
}

/// Why the configuration is unusable.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// A key is missing or invalid (the error names it).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The `faults` SPEC does not parse.
    #[error("invalid config: `faults`: {0}")]
    Faults(#[from] FaultSpecError),
}

impl From<SetupError> for ConfigError {
    /// The skeleton's one config error, naming the key.
    fn from(e: SetupError) -> Self {
        match e {
            SetupError::Config(e) => e,
            e @ SetupError::Faults(_) => ConfigError::rule("faults", e.to_string()),
        }
    }
}

impl Cli {
    /// Loads `--config` (if any) and applies the flags over it.
    pub fn resolve(&self) -> Result<Config, SetupError> {
        let file: FileConfig = lightseek_runtime::load_config(self.config.as_deref())?;
        merge(file, self)
    }
}

impl FileConfig {
    /// Each flag given replaces its key (the runtime's `Process::apply_cli`).
    pub fn apply_cli(&mut self, cli: &Cli) {
        let file = std::mem::take(self);
        let cli = cli.clone();
        *self = FileConfig {
            light_port: cli.light_port.or(file.light_port),
            motor_port: cli.motor_port.or(file.motor_port),
            motor: cli.motor.or(file.motor),
            preset: cli.preset.or(file.preset),
            prefix: cli.prefix.or(file.prefix),
            truth_csv: cli.truth_csv.or(file.truth_csv),
            timing_log: cli.timing_log.or(file.timing_log),
            seed: cli.seed.or(file.seed),
            start_heading: cli.start_heading.or(file.start_heading),
            faults: cli.faults.or(file.faults),
            duration: cli.duration.or(file.duration),
            sensor: cli.sensor.or(file.sensor),
            firmware_dir: cli.firmware_dir.or(file.firmware_dir),
            firmware_elf: cli.firmware_elf.or(file.firmware_elf),
        };
    }

    /// Checks the merged values (flags already applied), as [`merge`] does.
    pub fn validate(self) -> Result<Config, SetupError> {
        merge(self, &Cli::default())
    }
}

fn required(key: &str, value: Option<PathBuf>) -> Result<PathBuf, ConfigError> {
    match value {
        Some(p) if !p.as_os_str().is_empty() => Ok(p),
        _ => Err(ConfigError::invalid(key, "(none)", "is required (flag --light-port / --motor-port or the TOML key)")),
    }
}

/// Flags over file values, then validation.
pub fn merge(file: FileConfig, cli: &Cli) -> Result<Config, SetupError> {
    let light_port = required("light_port", cli.light_port.clone().or(file.light_port))?;
    let motor_port = required("motor_port", cli.motor_port.clone().or(file.motor_port))?;
    if same_path(&light_port, &motor_port) {
        return Err(ConfigError::invalid("motor_port", motor_port.display(), "must differ from light_port").into());
    }
    let prefix = cli.prefix.clone().or(file.prefix).unwrap_or_default();
    let start_heading_rad = cli.start_heading.or(file.start_heading);
    if let Some(h) = start_heading_rad
        && !h.is_finite()
    {
        return Err(ConfigError::invalid("start_heading", h, "must be finite").into());
    }
    let duration_s = cli.duration.or(file.duration);
    if let Some(d) = duration_s {
        lightseek_runtime::config::positive("duration", d).map_err(ConfigError::from)?;
    }
    let faults = match cli.faults.clone().or(file.faults) {
        Some(spec) => FaultPlan::parse(&spec)?,
        None => FaultPlan::default(),
    };
    let sensor = match cli.sensor.clone().or(file.sensor) {
        None => SensorSource::Fake,
        Some(name) => SensorSource::parse(&name).ok_or_else(|| {
            ConfigError::invalid("sensor", &name, "must be fake, firmware-bh1750 or firmware-photodiode")
        })?,
    };
    Ok(Config {
        sensor,
        firmware_dir: cli.firmware_dir.clone().or(file.firmware_dir).unwrap_or_else(BoardFiles::default_dir),
        firmware_elf: cli.firmware_elf.clone().or(file.firmware_elf),
        light_port,
        motor_port,
        motor: cli.motor.or(file.motor).unwrap_or_default(),
        preset: cli.preset.clone().or(file.preset).unwrap_or_else(|| "tb3".to_owned()),
        prefix,
        truth_csv: cli.truth_csv.clone().or(file.truth_csv),
        timing_log: cli.timing_log.clone().or(file.timing_log),
        seed: cli.seed.or(file.seed),
        start_heading_rad,
        faults,
        duration_s,
    })
}

fn same_path(a: &Path, b: &Path) -> bool {
    a == b
}
