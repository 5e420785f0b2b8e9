//! The one process skeleton: every lightseek binary is a [`Process`] and its `main` is
//! `lightseek_runtime::main::<P>()`.
//!
//! The skeleton does, in this order and the same way for every process:
//! 1. parse the command line (clap: `--help` and `--version` exit 0, a bad flag exits 2);
//! 2. load the TOML file named by [`Process::config_path`], or the defaults without one
//!    (unknown keys are refused by the config type's `deny_unknown_fields`, and toml's
//!    message names the key);
//! 3. apply the flags over the file ([`Process::apply_cli`], the one name for overrides);
//! 4. validate into [`Process::Valid`], a type only validation builds.
//!
//!    An error in steps 2-4 goes to stderr as `<name>: <error>` (logging is not up yet: its
//!    level is part of the config) and the process exits 2 ([`Exit::Config`]);
//! 5. set up logging from [`Process::log_level`] (`RUST_LOG` wins), then apply the config's
//!    `[rt]` if it has one for the skeleton ([`CommonSection`]; a setting the OS refuses is a
//!    warning);
//! 6. install the SIGINT/SIGTERM handler ([`Shutdown`]); failing that exits 5;
//! 7. call [`Process::run`], which sends READY through the [`Systemd`] handle when it is
//!    serving and feeds the watchdog from its loop;
//! 8. send STOPPING if READY was sent and the process did not send it itself;
//! 9. map the result: `Ok` exits 0, an error is logged once through tracing (unless it was
//!    [already reported](ExitReason::reported)) and exits with [`ExitReason::exit`].
//!
//! ```
//! use std::path::{Path, PathBuf};
//!
//! use lightseek_runtime::config::CommonSection;
//! use lightseek_runtime::{ConfigError, Exit, ExitReason, Process, Shutdown, Systemd};
//!
//! /// Counts to `limit` (the command line of a toy process).
//! #[derive(clap::Parser)]
//! #[command(name = "counter")]
//! struct Cli {
//!     /// TOML file.
//!     #[arg(long)]
//!     config: Option<PathBuf>,
//!     /// Overrides `limit`.
//!     #[arg(long)]
//!     limit: Option<u32>,
//! }
//!
//! #[derive(Default, serde::Deserialize)]
//! #[serde(default, deny_unknown_fields)]
//! struct Config {
//!     limit: u32,
//! }
//!
//! impl CommonSection for Config {
//!     fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
//!         None // no [rt]
//!     }
//! }
//!
//! /// Only `validate` builds it: the field is private to this module.
//! struct Valid {
//!     limit: u32,
//! }
//!
//! #[derive(Debug, thiserror::Error)]
//! #[error("counted past the limit")]
//! struct Overflow;
//!
//! impl ExitReason for Overflow {
//!     fn exit(&self) -> Exit {
//!         Exit::Fault
//!     }
//! }
//!
//! struct Counter;
//!
//! impl Process for Counter {
//!     type Cli = Cli;
//!     type Config = Config;
//!     type Valid = Valid;
//!     type Error = Overflow;
//!
//!     fn config_path(cli: &Cli) -> Option<&Path> {
//!         cli.config.as_deref()
//!     }
//!     fn apply_cli(config: &mut Config, cli: &Cli) {
//!         if let Some(limit) = cli.limit {
//!             config.limit = limit;
//!         }
//!     }
//!     fn validate(config: Config, _cli: &Cli) -> Result<Valid, ConfigError> {
//!         if config.limit == 0 {
//!             return Err(ConfigError::invalid("limit", config.limit, "must be > 0"));
//!         }
//!         Ok(Valid { limit: config.limit })
//!     }
//!     fn log_level(_valid: &Valid) -> &str {
//!         "info"
//!     }
//!     fn run(valid: Valid, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), Overflow> {
//!         systemd.ready();
//!         let mut n = 0;
//!         while !shutdown.requested() && n < valid.limit {
//!             n += 1;
//!             systemd.keep_alive();
//!         }
//!         if n > 3 { Err(Overflow) } else { Ok(()) }
//!     }
//! }
//!
//! // A binary's whole main: `fn main() -> std::process::ExitCode { lightseek_runtime::main::<Counter>() }`.
//! // `run` is the same after argument parsing, so the exit paths can be tried here:
//! let cli = |args: &[&str]| <Cli as clap::Parser>::parse_from(std::iter::once("counter").chain(args.iter().copied()));
//! assert_eq!(lightseek_runtime::run::<Counter>(cli(&["--limit", "3"])), Exit::Ok);
//! assert_eq!(lightseek_runtime::run::<Counter>(cli(&["--limit", "0"])), Exit::Config);
//! assert_eq!(lightseek_runtime::run::<Counter>(cli(&["--limit", "9"])), Exit::Fault);
//! ```

use std::path::Path;
use std::process::ExitCode;

use serde::de::DeserializeOwned;

use crate::config::{CommonSection, ConfigError, load_config};
use crate::exit::{Exit, ExitReason};
use crate::logging;
use crate::rt::{self, RtSettings};
use crate::shutdown::Shutdown;
use crate::systemd::Systemd;

/// One lightseek process: its command line, its config file, what validation makes of them,
/// and the work it does. The skeleton ([`main`], [`run`]) does the rest.
pub trait Process {
    /// The command line (clap). Its `#[command(name)]` prefixes errors printed before logging
    /// is up.
    type Cli: clap::Parser;
    /// The TOML file as written; the defaults are the file-less config. Use
    /// `#[serde(default, deny_unknown_fields)]` so a typo is an error naming the key.
    type Config: DeserializeOwned + Default + CommonSection;
    /// The checked configuration `run` works from. Give it private fields (or a private
    /// marker) so that only [`validate`](Self::validate) can build one.
    type Valid;
    /// Why `run` failed; its [`ExitReason`] picks the exit code.
    type Error: std::error::Error + ExitReason;

    /// The `--config FILE` flag, if given; `None` runs with `Config::default()`.
    fn config_path(cli: &Self::Cli) -> Option<&Path>;

    /// Writes each flag that was given over the config key it overrides.
    fn apply_cli(config: &mut Self::Config, cli: &Self::Cli);

    /// Checks every value (errors name the dotted key) and converts to the units the process
    /// uses. `cli` is there for flags that are not config keys (e.g. `--wait-for-port`).
    fn validate(config: Self::Config, cli: &Self::Cli) -> Result<Self::Valid, ConfigError>;

    /// The tracing filter to start with; `RUST_LOG` overrides it.
    fn log_level(valid: &Self::Valid) -> &str;

    /// The process's work, until `shutdown` is requested or it fails. Calls
    /// `systemd.ready()` once serving, and `systemd.keep_alive()` from its loop while healthy;
    /// it may send `systemd.stopping()` itself when its wind-down starts (else the skeleton
    /// sends it after `run` returns). Errors are returned, not logged: the skeleton logs them.
    fn run(valid: Self::Valid, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), Self::Error>;
}

/// The name a process's pre-logging errors carry: clap's command name.
pub fn name<P: Process>() -> String {
    <P::Cli as clap::CommandFactory>::command().get_name().to_owned()
}

/// A binary's `main`: parses the command line (clap exits by itself for `--help` or a bad
/// flag), then [`run`].
pub fn main<P: Process>() -> ExitCode {
    run::<P>(<P::Cli as clap::Parser>::parse()).into()
}

/// Steps 2-4: file (or defaults), flags over it, validation.
pub fn configure<P: Process>(cli: &P::Cli) -> Result<P::Valid, ConfigError> {
    configure_with_rt::<P>(cli).map(|(valid, _)| valid)
}

/// [`configure`], and the `[rt]` the skeleton applies ([`CommonSection::skeleton_rt`]), checked.
fn configure_with_rt<P: Process>(cli: &P::Cli) -> Result<(P::Valid, Option<RtSettings>), ConfigError> {
    let mut config: P::Config = load_config(P::config_path(cli))?;
    P::apply_cli(&mut config, cli);
    let rt = config.skeleton_rt().filter(|rt| !rt.is_none());
    if let Some(rt) = &rt {
        rt.check()?;
    }
    Ok((P::validate(config, cli)?, rt))
}

/// Everything after argument parsing (see the [module docs](self)); returns how the process
/// ended.
pub fn run<P: Process>(cli: P::Cli) -> Exit {
    let (valid, rt) = match configure_with_rt::<P>(&cli) {
        Ok(v) => v,
        Err(e) => {
            // Logging is not set up yet: its level is part of the config.
            eprintln!("{}: {e}", name::<P>());
            return Exit::Config;
        }
    };
    drop(cli);
    logging::init(P::log_level(&valid));
    if let Some(rt) = rt {
        let report = rt::apply(&rt);
        for w in &report.warnings {
            tracing::warn!("{w}");
        }
        tracing::info!(fifo = report.fifo, mlocked = report.mlocked, pinned = report.pinned, "[rt] applied");
    }
    let shutdown = match Shutdown::install() {
        Ok(s) => s,
        Err(e) => {
            tracing::error!("{e}");
            return Exit::Fault;
        }
    };
    let mut systemd = Systemd::from_env();
    let result = P::run(valid, &shutdown, &mut systemd);
    if systemd.is_ready() {
        systemd.stopping();
    }
    match result {
        Ok(()) => Exit::Ok,
        Err(e) => {
            if !e.reported() {
                tracing::error!("{e}");
            }
            e.exit()
        }
    }
}
