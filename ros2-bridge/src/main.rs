//! `ros2-bridge`: see the library crate ([`ros2_bridge::process`]) and docs/ros2.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<ros2_bridge::process::Ros2Bridge>()
}
