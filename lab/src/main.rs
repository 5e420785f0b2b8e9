//! `lightseek-lab`: the laptop's tools, out of the robot's `lightseek` by construction (the ops
//! tool in cli/ does not link this crate). Offline simulation and tuning on the deterministic
//! harness, the loopback demo of the real processes, and the measurements (bench, soak,
//! record-bench).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod demo;
mod explore;
mod fleet_bench;
mod fleet_matrix;
mod found;
mod matrix;
mod plot;
mod record_bench;
mod record_demo;
mod simulate;
mod soak;
mod stack_choice;
mod sweep;

#[derive(Parser)]
#[command(
    name = "lightseek-lab",
    version,
    about = "The lightseek lab, for a laptop: simulate, tune, run the demo, measure. The robot's commands are `lightseek`'s."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Bench(Box<bench::Args>),
    /// Run the whole process stack against the simulated TB3 (fake devices on ptys) and report.
    Demo(Box<demo::Args>),
    /// Seeded missions of the whole stack with random fault schedules; invariants checked every step, failures shrunk.
    Explore(Box<explore::Args>),
    /// Judge designs over the evaluation matrix (starts, headings, lamp heights, noise, lag, motor paths) in parallel.
    Matrix(Box<matrix::Args>),
    /// Issue 26's fleet matrix on the deterministic harness: 3 robots linked (cut or not) against the same robots alone.
    FleetMatrix(Box<fleet_matrix::Args>),
    /// Measure the fleet link: CPU, RSS and bytes of N links on localhost, the daemon's overruns beside them.
    FleetBench(Box<fleet_bench::Args>),
    /// Draw the figures of `simulate` from a recording (true path in the simulator, odometry path on the robot).
    Plot(plot::Args),
    /// Measure the recorder at the stack's rates: its CPU and RSS, file growth, the daemon's timing without and with it.
    RecordBench(record_bench::Args),
    /// Run one offline simulation of a preset (no processes, faster than real time).
    Simulate(simulate::Args),
    /// Kill random processes of a loopback run N times (restarting them) and report stop latencies and leaks.
    Soak(Box<soak::Args>),
    /// Search controller parameters on the TB3 plant, ranked by the worst case.
    Sweep(Box<sweep::Args>),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Bench(a) => bench::run(&a),
        Command::Demo(a) => demo::run(&a),
        Command::Explore(a) => explore::run(&a),
        Command::FleetBench(a) => fleet_bench::run(&a),
        Command::FleetMatrix(a) => fleet_matrix::run(&a),
        Command::Matrix(a) => matrix::run(&a),
        Command::Plot(a) => plot::run(&a),
        Command::RecordBench(a) => record_bench::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Soak(a) => soak::run(&a),
        Command::Sweep(a) => sweep::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
