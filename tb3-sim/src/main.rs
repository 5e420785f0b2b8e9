//! `tb3-sim`: see the library crate ([`tb3_sim::process`]) and README.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<tb3_sim::process::Tb3Sim>()
}
