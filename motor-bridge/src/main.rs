//! `motor-bridge`: see the library crate ([`motor_bridge::process`]) and README.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<motor_bridge::process::MotorBridge>()
}
