//! `tb3-sim`: see the library crate ([`lightseek_tb3_sim::process`]) and README.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<lightseek_tb3_sim::process::Tb3Sim>()
}
