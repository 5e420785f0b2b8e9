//! `lightseek check-config FILE`: validates a configuration file before anything moves. Every
//! rule of the program that reads the file is applied; the first broken one is reported with
//! the file, its dotted key and the rule, and the exit code is 2. It knows every file shipped
//! in `deploy/config/` and `presets/` (the test lists those directories, so a new file is
//! covered by it).

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

/// Which program reads the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Kind {
    /// lightseekd's config.
    Daemon,
    /// sensor-driver's config.
    SensorDriver,
    /// motor-bridge's config.
    MotorBridge,
    /// The recorder's config (`lightseek record`, `record.toml`).
    Record,
    /// The ROS 2 bridge's config (`ros2.toml`).
    Ros2,
    /// A controller/simulation preset (`lightseek-lab simulate --preset FILE`, lightseekd `preset`).
    Preset,
    /// A fleet file (`presets/fleet/*.toml`, `lightseek-lab simulate --fleet FILE`).
    Fleet,
    /// The fleet link's config (`fleet-link.toml`).
    FleetLink,
}

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The TOML file.
    file: PathBuf,
    /// What the file configures; guessed if omitted: by its name (lightseekd*.toml,
    /// sensor-driver*.toml, motor-bridge*.toml, record*.toml, ros2*.toml, fleet-link*.toml), else a file with
    /// `[[robots]]` is a fleet file and one with a `[controller]` table a preset.
    #[arg(long, value_enum)]
    kind: Option<Kind>,
}

fn guess(path: &Path, text: &str) -> Option<Kind> {
    let name = path.file_name()?.to_string_lossy().to_string();
    let by_name = [
        ("lightseekd", Kind::Daemon),
        ("sensor-driver", Kind::SensorDriver),
        ("motor-bridge", Kind::MotorBridge),
        ("record", Kind::Record),
        ("ros2", Kind::Ros2),
        ("fleet-link", Kind::FleetLink),
    ];
    if let Some((_, kind)) = by_name.iter().find(|(prefix, _)| name.starts_with(prefix)) {
        Some(*kind)
    } else if text.contains("[[robots]]") {
        Some(Kind::Fleet)
    } else if text.contains("[controller") {
        Some(Kind::Preset)
    } else {
        None
    }
}

/// `text` as the config type `T`; the message names the file, the key and its line (as text:
/// its source is in it already, and a chain would print it twice).
fn parse_config<T: serde::de::DeserializeOwned>(origin: &str, text: &str) -> Result<T> {
    lightseek_runtime::config::parse_config(origin, text).map_err(|e| anyhow!("{e}"))
}

/// The `[rt]` the process skeleton checks before validation (lightseekd checks its own).
fn check_rt(origin: &str, cfg: &impl lightseek_runtime::config::CommonSection) -> Result<()> {
    match cfg.skeleton_rt() {
        Some(rt) => rt.check().map_err(|e| anyhow!("{origin}: {e}")),
        None => Ok(()),
    }
}

/// Checks `text` as a `kind` file; `origin` names it in messages (a parse error names it
/// itself, a broken rule gets it in front).
pub(crate) fn check(kind: Kind, origin: &str, text: &str) -> Result<String> {
    let invalid = |e: &dyn std::fmt::Display| anyhow!("{origin}: {e}");
    match kind {
        Kind::Daemon => {
            let cfg: lightseek_daemon::config::DaemonConfig = parse_config(origin, text)?;
            let valid = cfg.validate().map_err(|e| invalid(&e))?;
            let period = match valid.tuned_dt_s() {
                Some(dt_s) => format!(" (rate_hz; the controller's dt_s {dt_s} s is replaced)"),
                None => String::new(),
            };
            Ok(format!("lightseekd config, {} at {} Hz{period}", valid.source(), valid.rate_hz()))
        }
        Kind::SensorDriver => {
            let cfg: lightseek_sensor_driver::config::FileConfig = parse_config(origin, text)?;
            check_rt(origin, &cfg)?;
            let s = lightseek_sensor_driver::config::Settings::validate(&cfg, false).map_err(|e| invalid(&e))?;
            Ok(format!("sensor-driver config, port {}", s.port()))
        }
        Kind::MotorBridge => {
            let cfg: lightseek_motor_bridge::config::Config = parse_config(origin, text)?;
            check_rt(origin, &cfg)?;
            let s = cfg.validate().map_err(|e| invalid(&e))?;
            Ok(format!("motor-bridge config, {} mode on {}", s.mode.name(), s.port.display()))
        }
        Kind::Record => {
            let cfg: lightseek_record::RecordConfig = parse_config(origin, text)?;
            check_rt(origin, &cfg)?;
            let (dir, live) = (cfg.dir.display().to_string(), cfg.live.clone());
            lightseek_record::process::validate(cfg).map_err(|e| invalid(&e))?;
            let live =
                if live.enabled { format!("live view on {}:{}", live.bind, live.port) } else { "no live view".into() };
            Ok(format!("recorder config, recordings in {dir}, {live}"))
        }
        Kind::Ros2 => {
            let cfg: lightseek_ros2::config::Config = parse_config(origin, text)?;
            check_rt(origin, &cfg)?;
            // The file alone: the unit's ROS_DOMAIN_ID, if any, is not this shell's.
            let v = cfg.validate(None).map_err(|e| invalid(&e))?;
            let on = |b: bool| if b { "on" } else { "off" };
            Ok(format!(
                "ROS 2 bridge config, domain {} (unless ROS_DOMAIN_ID), cmd_vel {}, services {}",
                v.domain_id,
                on(v.cmd_vel.is_some()),
                on(v.services_timeout_ns.is_some())
            ))
        }
        Kind::FleetLink => {
            let cfg: lightseek_fleet::config::Config = parse_config(origin, text)?;
            let v = cfg.validate().map_err(|e| invalid(&e))?;
            let p = v.params;
            Ok(format!(
                "fleet-link config, robot {} starting at ({}, {}) heading {:.1} deg, listen {:?}, connect {:?}",
                p.robot_id,
                p.start.x_m,
                p.start.y_m,
                p.start.theta_rad.to_degrees(),
                v.zenoh.listen,
                v.zenoh.connect
            ))
        }
        Kind::Preset => crate::check_controller::check(origin, text),
        Kind::Fleet => {
            let fleet = lightseek_world::fleet::FleetConfig::from_toml_str(text).map_err(|e| invalid(&e))?;
            // Its robots run the preset's controller: the part lightseekd would read.
            let controller = lightseek_control::presets::load_controller(&fleet.preset)
                .map_err(|e| anyhow!("{origin}: `preset` = {:?}: {e}", fleet.preset))?;
            controller.validate().map_err(|e| anyhow!("{origin}: preset `{}`: {e}", fleet.preset))?;
            Ok(format!(
                "fleet file, {} robots on preset `{}` (the run is checked by lightseek-lab simulate)",
                fleet.robots.len(),
                fleet.preset
            ))
        }
    }
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let text = std::fs::read_to_string(&args.file).map_err(|e| anyhow!("cannot read {}: {e}", args.file.display()))?;
    let origin = args.file.display().to_string();
    let Some(kind) = args.kind.or_else(|| guess(&args.file, &text)) else {
        bail!(
            "{origin}: cannot tell what this file configures; pass \
             --kind daemon|sensor-driver|motor-bridge|record|ros2|fleet-link|preset|fleet"
        );
    };
    let what = check(kind, &origin, &text)?;
    println!("ok: {origin} is a valid {what}");
    Ok(())
}
