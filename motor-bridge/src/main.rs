//! `motor-bridge`: see the library crate ([`lightseek_motor_bridge::process`]) and README.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<lightseek_motor_bridge::process::MotorBridge>()
}
