//! The process skeleton's exit paths: each way a process can end maps to one exit code.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::path::{Path, PathBuf};

use lightseek_runtime::{ConfigError, Exit, ExitReason, Process, Shutdown, Systemd, configure, run};

/// Test process: `--fail` picks how `run` ends.
#[derive(Debug, clap::Parser)]
#[command(name = "probe")]
struct Cli {
    #[arg(long)]
    config: Option<PathBuf>,
    #[arg(long)]
    rate_hz: Option<f64>,
    #[arg(long)]
    fail: Option<String>,
}

#[derive(Debug, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Config {
    rate_hz: Option<f64>,
    log_level: Option<String>,
    rt: lightseek_runtime::rt::RtSettings,
}

impl lightseek_runtime::config::CommonSection for Config {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        Some(self.rt)
    }
}

#[derive(Debug)]
struct Valid {
    rate_hz: f64,
    log_level: String,
    fail: Option<String>,
}

#[derive(Debug, thiserror::Error)]
enum ProbeError {
    #[error("serial port /dev/x not found")]
    Device,
    #[error("bus refused")]
    Bus,
    #[error("fault")]
    Fault,
}

impl ExitReason for ProbeError {
    fn exit(&self) -> Exit {
        match self {
            ProbeError::Device => Exit::Device,
            ProbeError::Bus => Exit::Bus,
            ProbeError::Fault => Exit::Fault,
        }
    }
}

/// Any error `run` may return here: the probe's own or one it already reported.
#[derive(Debug, thiserror::Error)]
enum RunError {
    #[error(transparent)]
    Probe(#[from] ProbeError),
    #[error(transparent)]
    Reported(#[from] lightseek_runtime::Reported),
}

impl ExitReason for RunError {
    fn exit(&self) -> Exit {
        match self {
            RunError::Probe(e) => e.exit(),
            RunError::Reported(r) => r.exit(),
        }
    }
    fn reported(&self) -> bool {
        matches!(self, RunError::Reported(_))
    }
}

struct Probe;

impl Process for Probe {
    type Cli = Cli;
    type Config = Config;
    type Valid = Valid;
    type Error = RunError;

    fn config_path(cli: &Cli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut Config, cli: &Cli) {
        if cli.rate_hz.is_some() {
            config.rate_hz = cli.rate_hz;
        }
    }

    fn validate(config: Config, cli: &Cli) -> Result<Valid, ConfigError> {
        let rate_hz = lightseek_runtime::config::positive("rate_hz", config.rate_hz.unwrap_or(100.0))?;
        Ok(Valid { rate_hz, log_level: config.log_level.unwrap_or_else(|| "info".into()), fail: cli.fail.clone() })
    }

    fn log_level(valid: &Valid) -> &str {
        &valid.log_level
    }

    fn run(valid: Valid, _shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), RunError> {
        systemd.ready();
        assert!(valid.rate_hz > 0.0);
        match valid.fail.as_deref() {
            None => Ok(()),
            Some("device") => Err(ProbeError::Device.into()),
            Some("bus") => Err(ProbeError::Bus.into()),
            Some("fault") => Err(ProbeError::Fault.into()),
            Some("reported") => Exit::Device.into_result().map_err(RunError::from),
            Some(other) => panic!("unknown --fail {other}"),
        }
    }
}

fn cli(args: &[&str]) -> Cli {
    <Cli as clap::Parser>::parse_from(std::iter::once("probe").chain(args.iter().copied()))
}

fn file(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::NamedTempFile::new().unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f
}

#[test]
fn a_clean_run_exits_0() {
    assert_eq!(run::<Probe>(cli(&[])), Exit::Ok);
    assert_eq!(Exit::Ok.code(), 0);
}

#[test]
fn an_unreadable_file_exits_2_naming_the_path() {
    let args = cli(&["--config", "/nonexistent/probe.toml"]);
    let e = configure::<Probe>(&args).unwrap_err();
    assert!(matches!(e, ConfigError::Read { .. }) && e.to_string().contains("/nonexistent/probe.toml"), "{e}");
    assert_eq!(run::<Probe>(args), Exit::Config);
    assert_eq!(Exit::Config.code(), 2);
}

#[test]
fn an_unknown_key_exits_2_naming_the_key() {
    let f = file("rate_hz = 5.0\nrtae_hz = 5.0\n");
    let path = f.path().to_str().unwrap();
    let e = configure::<Probe>(&cli(&["--config", path])).unwrap_err().to_string();
    assert!(e.contains("rtae_hz") && e.contains(path), "{e}");
    assert_eq!(run::<Probe>(cli(&["--config", path])), Exit::Config);
}

#[test]
fn an_invalid_value_exits_2_naming_the_key_whether_from_file_or_flag() {
    let f = file("rate_hz = -1.0\n");
    let path = f.path().to_str().unwrap();
    let e = configure::<Probe>(&cli(&["--config", path])).unwrap_err().to_string();
    assert!(e.contains("`rate_hz`") && e.contains("> 0"), "{e}");
    assert_eq!(run::<Probe>(cli(&["--config", path])), Exit::Config);
    // The flag wins over the file: a good flag repairs the file's bad value ...
    assert!(configure::<Probe>(&cli(&["--config", path, "--rate-hz", "50"])).is_ok());
    // ... and a bad flag is named by the key it overrides.
    let e = configure::<Probe>(&cli(&["--rate-hz", "0"])).unwrap_err().to_string();
    assert!(e.contains("`rate_hz`"), "{e}");
    assert_eq!(run::<Probe>(cli(&["--rate-hz", "0"])), Exit::Config);
}

#[test]
fn the_skeleton_checks_and_applies_the_rt_section() {
    let f = file("[rt]\nfifo_priority = 0\n");
    let path = f.path().to_str().unwrap();
    let e = configure::<Probe>(&cli(&["--config", path])).unwrap_err();
    assert_eq!(e.key(), Some("rt.fifo_priority"));
    assert!(e.to_string().ends_with("0: must be within 1..=99\n"), "{e:?}");
    assert_eq!(run::<Probe>(cli(&["--config", path])), Exit::Config);
    // A CPU that does not exist is the OS's refusal: a warning, and the process runs.
    let f = file("[rt]\ncpu = 100000\n");
    assert_eq!(run::<Probe>(cli(&["--config", f.path().to_str().unwrap()])), Exit::Ok);
    let f = file("[rt]\nfifo_prio = 5\n");
    let e = configure::<Probe>(&cli(&["--config", f.path().to_str().unwrap()])).unwrap_err().to_string();
    assert!(e.contains("fifo_prio"), "{e}");
}

#[test]
fn a_wrong_type_exits_2_naming_the_key() {
    let f = file("rate_hz = 'fast'\n");
    let e = configure::<Probe>(&cli(&["--config", f.path().to_str().unwrap()])).unwrap_err().to_string();
    assert!(e.contains("rate_hz"), "{e}");
}

#[test]
fn run_errors_exit_with_their_reason() {
    assert_eq!(run::<Probe>(cli(&["--fail", "device"])), Exit::Device);
    assert_eq!(run::<Probe>(cli(&["--fail", "bus"])), Exit::Bus);
    assert_eq!(run::<Probe>(cli(&["--fail", "fault"])), Exit::Fault);
    assert_eq!(run::<Probe>(cli(&["--fail", "reported"])), Exit::Device);
    assert_eq!([Exit::Device.code(), Exit::Bus.code(), Exit::Fault.code()], [3, 4, 5]);
}

#[test]
fn reported_errors_are_not_logged_again() {
    let r = Exit::Bus.into_result().unwrap_err();
    assert!(r.reported() && r.exit() == Exit::Bus);
    assert!(Exit::Ok.into_result().is_ok());
    assert!(!ProbeError::Bus.reported());
}

#[test]
fn the_process_name_is_clap_s() {
    assert_eq!(lightseek_runtime::process::name::<Probe>(), "probe");
}

#[test]
fn a_second_install_returns_the_same_flag() {
    let a = Shutdown::install().unwrap();
    let b = Shutdown::install().unwrap();
    assert!(!a.requested() && !b.requested());
    // Not requested here: other tests in this binary share the process's flag.
}

#[test]
fn a_processs_own_rule_keeps_its_message_and_key() {
    let e = ConfigError::rule("faults", "invalid config: `faults`: bad spec");
    assert_eq!(e.to_string(), "invalid config: `faults`: bad spec");
    assert_eq!(e.key(), Some("faults"));
}
