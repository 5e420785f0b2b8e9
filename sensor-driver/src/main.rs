//! `sensor-driver`: see the library crate and README.md.
#![warn(unreachable_pub)]

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<sensor_driver::app::SensorDriver>()
}
