//! `lightseekd`: the control daemon, on the shared process skeleton.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<lightseek_daemon::Lightseekd>()
}
