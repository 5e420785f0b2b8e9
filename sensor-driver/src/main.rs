//! `sensor-driver`: see the library crate and README.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<sensor_driver::app::SensorDriver>()
}
