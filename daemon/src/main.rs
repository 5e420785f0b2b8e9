//! `lightseekd`: the control daemon, on the shared process skeleton.
#![warn(unreachable_pub)]

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<lightseekd::Lightseekd>()
}
