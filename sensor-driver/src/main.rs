//! `sensor-driver`: see the library crate and README.md.

fn main() -> std::process::ExitCode {
    lightseek_runtime::main::<lightseek_sensor_driver::app::SensorDriver>()
}
