//! `GroundTruth`: what really happened in the simulated world, published by `tb3-sim`.
//!
//! Only the simulator publishes it; tests and the demo's report judge a run against it,
//! while the control stack itself never subscribes (the real robot has no such topic).

use crate::decl::*;

payload! {
    /// One ground-truth record of the simulated world (100 Hz or more).
    pub struct GroundTruth as "lightseek::GroundTruth", 112 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the world was in this state.
        pub t_ns: u64 ["ns"],
        /// Simulated time since the simulator started.
        pub t_s: f64 ["s"],
        /// True x position of the light sensor (world frame).
        pub x_m: f64 ["m"],
        /// True y position of the light sensor.
        pub y_m: f64 ["m"],
        /// True heading of the robot, wrapped to [-pi, pi).
        pub theta_rad: f64 ["rad"],
        /// Light source x position.
        pub src_x_m: f64 ["m"],
        /// Light source y position.
        pub src_y_m: f64 ["m"],
        /// Noise-free light value at the sensor.
        pub light: f64 ["raw"],
        /// Linear velocity the motor device was last commanded, after its clamping and watchdogs.
        pub cmd_v_mps: f64 ["m/s"],
        /// Angular velocity the motor device was last commanded, likewise.
        pub cmd_w_radps: f64 ["rad/s"],
        /// Actual left wheel speed, positive drives the robot forward.
        pub wheel_l_radps: f64 ["rad/s"],
        /// Actual right wheel speed, positive drives the robot forward.
        pub wheel_r_radps: f64 ["rad/s"],
        /// 1 while a device watchdog or torque-off holds the wheels at zero, else 0.
        pub motor_zeroed: u32 ["-"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doc_table_agrees() {
        let doc = include_str!("../../../../docs/bus.md");
        let heading = format!("### `{}`", GroundTruth::TYPE_NAME);
        let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
        assert!(lines.next().is_some(), "docs/bus.md lacks {heading}");
        let size_line = format!("Size: {} bytes. Alignment: {} bytes.", GroundTruth::LAYOUT.size, 8);
        let section: Vec<&str> = lines.take_while(|l| !l.starts_with('#')).collect();
        assert!(section.iter().any(|l| l.trim() == size_line), "{size_line}");
        let rows: Vec<(usize, usize, &str, &str, &str)> = section
            .iter()
            .filter(|l| l.starts_with('|'))
            .skip(2)
            .map(|l| {
                let c: Vec<&str> = l.trim().trim_matches('|').split('|').map(|c| c.trim().trim_matches('`')).collect();
                (c[0].parse().unwrap_or(usize::MAX), c[1].parse().unwrap_or(usize::MAX), c[2], c[3], c[4])
            })
            .collect();
        let code: Vec<(usize, usize, &str, &str, &str)> =
            GroundTruth::LAYOUT.fields.iter().map(|f| (f.offset, f.size, f.name, f.c_type, f.unit)).collect();
        assert_eq!(rows, code);
    }
}
