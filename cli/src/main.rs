//! `lightseek`: the ops tool, the robot's command and the same on a laptop. It has the operations
//! commands only, by construction: the laptop's tools (simulate, matrix, the demo, bench, ...)
//! are `lightseek-lab` (lab/), a crate this one does not link.

use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand};

mod bus_owner;
mod check_config;
mod check_controller;
mod found;
mod recover_cmd;
mod replay_cmd;
mod seek;
mod status;

/// Where a command this tool lacks may be: said after clap's "unrecognized subcommand".
const LAB_HINT: &str = "simulation, tuning, the demo and the benchmarks are the laptop's `lightseek-lab` \
                        (`cargo run --release -p lightseek-lab -- --help`)";

#[derive(Parser)]
#[command(
    name = "lightseek",
    version,
    about = "Model-free light-source seeking for the TurtleBot3: ESC + GEKF",
    after_help = "Simulation, tuning, the demo and the benchmarks are `lightseek-lab`, for a laptop (lab/)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a config file (lightseekd, sensor-driver, motor-bridge or a preset) before anything moves.
    CheckConfig(check_config::Args),
    /// Record every bus topic to MCAP and serve the live Foxglove view (the recorder process).
    Record(Box<lightseek_record::RecordCli>),
    /// Repair recordings whose recorder died (kill -9, power cut) so that every MCAP reader opens them.
    Recover(recover_cmd::Args),
    /// Re-run a recording through the daemon's tick: every command bit for bit, or another tuning open loop.
    Replay(replay_cmd::Args),
    /// Start, pause or resume seeking: ask the daemon to change its operating mode.
    Seek(seek::Args),
    /// Show the live bus: each topic's rate and sample age, each process' health, the mode.
    Status(status::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.kind() == ErrorKind::InvalidSubcommand => {
            eprint!("{e}");
            eprintln!("\nnote: {LAB_HINT}");
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::CheckConfig(a) => check_config::run(&a),
        // The recorder is a process: the runtime's skeleton owns its exit code.
        Command::Record(a) => return lightseek_runtime::run::<lightseek_record::RecordProcess>(*a).into(),
        Command::Recover(a) => recover_cmd::run(&a),
        Command::Replay(a) => replay_cmd::run(&a),
        Command::Seek(a) => seek::run(&a),
        Command::Status(a) => status::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
