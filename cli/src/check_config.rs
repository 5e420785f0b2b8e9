//! `lightseek check-config FILE`: validates a configuration file before anything moves. Every
//! rule of the process that reads the file is applied; the first broken one is reported with
//! its key and the rule, and the exit code is 2.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use lightseek_runtime::config::parse_config;

/// Which program reads the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Kind {
    /// lightseekd's config.
    Daemon,
    /// sensor-driver's config.
    SensorDriver,
    /// motor-bridge's config.
    MotorBridge,
    /// A controller/simulation preset (`lightseek-lab simulate --preset FILE`, lightseekd `preset`).
    Preset,
}

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The TOML file.
    file: PathBuf,
    /// What the file configures; guessed from its name (lightseekd.toml, sensor-driver.toml,
    /// motor-bridge*.toml, anything else with a [controller] table: a preset) if omitted.
    #[arg(long, value_enum)]
    kind: Option<Kind>,
}

fn guess(path: &Path, text: &str) -> Option<Kind> {
    let name = path.file_name()?.to_string_lossy().to_string();
    if name.starts_with("lightseekd") {
        Some(Kind::Daemon)
    } else if name.starts_with("sensor-driver") {
        Some(Kind::SensorDriver)
    } else if name.starts_with("motor-bridge") {
        Some(Kind::MotorBridge)
    } else if text.contains("[controller") {
        Some(Kind::Preset)
    } else {
        None
    }
}

/// Checks `text` as a `kind` file; `origin` names it in messages.
pub(crate) fn check(kind: Kind, origin: &str, text: &str) -> Result<String> {
    match kind {
        Kind::Daemon => {
            let cfg: lightseekd::config::DaemonConfig = parse_config(origin, text)?;
            let valid = cfg.validate().map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
            let period = match valid.tuned_dt_s() {
                Some(dt_s) => format!(" (rate_hz; the controller's dt_s {dt_s} s is replaced)"),
                None => String::new(),
            };
            Ok(format!("lightseekd config, {} at {} Hz{period}", valid.source(), valid.rate_hz()))
        }
        Kind::SensorDriver => {
            let cfg: sensor_driver::config::FileConfig = parse_config(origin, text)?;
            let s = sensor_driver::config::Settings::validate(&cfg, false)?;
            Ok(format!("sensor-driver config, port {}", s.port()))
        }
        Kind::MotorBridge => {
            let cfg: motor_bridge::config::Config = parse_config(origin, text)?;
            let s = cfg.validate()?;
            Ok(format!("motor-bridge config, {} mode on {}", s.mode.name(), s.port.display()))
        }
        Kind::Preset => crate::check_controller::check(origin, text),
    }
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let text =
        std::fs::read_to_string(&args.file).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", args.file.display()))?;
    let origin = args.file.display().to_string();
    let Some(kind) = args.kind.or_else(|| guess(&args.file, &text)) else {
        bail!("{origin}: cannot tell what this file configures; pass --kind daemon|sensor-driver|motor-bridge|preset");
    };
    let what = check(kind, &origin, &text)?;
    println!("ok: {origin} is a valid {what}");
    Ok(())
}
