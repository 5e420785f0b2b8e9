//! `GroundTruth`: what really happened in the simulated world, published by `tb3-sim`.
//!
//! Only the simulator publishes it; tests and the demo's report judge a run against it,
//! while the control stack itself never subscribes (the real robot has no such topic).

use iceoryx2::prelude::ZeroCopySend;

use crate::layout::{FieldLayout, PayloadLayout};

/// One ground-truth record of the simulated world (100 Hz or more).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::GroundTruth")]
pub struct GroundTruth {
    /// Publisher sequence number, +1 per record, starting at 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when the world was in this state.
    pub t_ns: u64,
    /// Simulated time since the simulator started.
    pub t_s: f64,
    /// True x position of the light sensor (world frame).
    pub x_m: f64,
    /// True y position of the light sensor.
    pub y_m: f64,
    /// True heading of the robot, wrapped to [-pi, pi).
    pub theta_rad: f64,
    /// Light source x position.
    pub src_x_m: f64,
    /// Light source y position.
    pub src_y_m: f64,
    /// Noise-free light value at the sensor.
    pub light: f64,
    /// Linear velocity the motor device was last commanded, after its clamping and watchdogs.
    pub cmd_v_mps: f64,
    /// Angular velocity the motor device was last commanded, likewise.
    pub cmd_w_radps: f64,
    /// Actual left wheel speed, positive drives the robot forward.
    pub wheel_l_radps: f64,
    /// Actual right wheel speed, positive drives the robot forward.
    pub wheel_r_radps: f64,
    /// 1 while a device watchdog or torque-off holds the wheels at zero, else 0.
    pub motor_zeroed: u32,
    /// Explicit padding to the 8-byte alignment; always 0.
    pub _pad: u32,
}

const _: () = assert!(core::mem::size_of::<GroundTruth>() == 112);
const _: () = assert!(core::mem::align_of::<GroundTruth>() == 8);
const _: () = assert!(GroundTruth::LAYOUT.is_dense());
const _: () = assert!(GroundTruth::LAYOUT.size == core::mem::size_of::<GroundTruth>());

impl GroundTruth {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::GroundTruth";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 112,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("t_s", 16, 8, "double", "s"),
            FieldLayout::new("x_m", 24, 8, "double", "m"),
            FieldLayout::new("y_m", 32, 8, "double", "m"),
            FieldLayout::new("theta_rad", 40, 8, "double", "rad"),
            FieldLayout::new("src_x_m", 48, 8, "double", "m"),
            FieldLayout::new("src_y_m", 56, 8, "double", "m"),
            FieldLayout::new("light", 64, 8, "double", "raw"),
            FieldLayout::new("cmd_v_mps", 72, 8, "double", "m/s"),
            FieldLayout::new("cmd_w_radps", 80, 8, "double", "rad/s"),
            FieldLayout::new("wheel_l_radps", 88, 8, "double", "rad/s"),
            FieldLayout::new("wheel_r_radps", 96, 8, "double", "rad/s"),
            FieldLayout::new("motor_zeroed", 104, 4, "uint32_t", "-"),
            FieldLayout::new("_pad", 108, 4, "uint32_t", "-"),
        ],
    };

    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            seq: 0,
            t_ns: 0,
            t_s: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            theta_rad: 0.0,
            src_x_m: 0.0,
            src_y_m: 0.0,
            light: 0.0,
            cmd_v_mps: 0.0,
            cmd_w_radps: 0.0,
            wheel_l_radps: 0.0,
            wheel_r_radps: 0.0,
            motor_zeroed: 0,
            _pad: 0,
        }
    }
}

impl Default for GroundTruth {
    fn default() -> Self {
        Self::zeroed()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{offset_of, size_of_val};

    #[test]
    fn matches_its_table() {
        let z = GroundTruth::zeroed();
        let fields: [(&str, usize, usize); 15] = [
            ("seq", offset_of!(GroundTruth, seq), size_of_val(&z.seq)),
            ("t_ns", offset_of!(GroundTruth, t_ns), size_of_val(&z.t_ns)),
            ("t_s", offset_of!(GroundTruth, t_s), size_of_val(&z.t_s)),
            ("x_m", offset_of!(GroundTruth, x_m), size_of_val(&z.x_m)),
            ("y_m", offset_of!(GroundTruth, y_m), size_of_val(&z.y_m)),
            ("theta_rad", offset_of!(GroundTruth, theta_rad), size_of_val(&z.theta_rad)),
            ("src_x_m", offset_of!(GroundTruth, src_x_m), size_of_val(&z.src_x_m)),
            ("src_y_m", offset_of!(GroundTruth, src_y_m), size_of_val(&z.src_y_m)),
            ("light", offset_of!(GroundTruth, light), size_of_val(&z.light)),
            ("cmd_v_mps", offset_of!(GroundTruth, cmd_v_mps), size_of_val(&z.cmd_v_mps)),
            ("cmd_w_radps", offset_of!(GroundTruth, cmd_w_radps), size_of_val(&z.cmd_w_radps)),
            ("wheel_l_radps", offset_of!(GroundTruth, wheel_l_radps), size_of_val(&z.wheel_l_radps)),
            ("wheel_r_radps", offset_of!(GroundTruth, wheel_r_radps), size_of_val(&z.wheel_r_radps)),
            ("motor_zeroed", offset_of!(GroundTruth, motor_zeroed), size_of_val(&z.motor_zeroed)),
            ("_pad", offset_of!(GroundTruth, _pad), size_of_val(&z._pad)),
        ];
        assert_eq!(fields.len(), GroundTruth::LAYOUT.fields.len());
        for ((name, offset, size), row) in fields.iter().zip(GroundTruth::LAYOUT.fields) {
            assert_eq!((*name, *offset, *size), (row.name, row.offset, row.size));
        }
    }

    #[test]
    fn type_name_and_doc_table_agree() {
        // SAFETY: `type_name` only returns a static string.
        assert_eq!(unsafe { GroundTruth::type_name() }, GroundTruth::TYPE_NAME);
        let doc = include_str!("../../../../docs/bus.md");
        let heading = format!("### `{}`", GroundTruth::TYPE_NAME);
        let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
        assert!(lines.next().is_some(), "docs/bus.md lacks {heading}");
        let size_line = format!("Size: {} bytes. Alignment: {} bytes.", GroundTruth::LAYOUT.size, 8);
        let section: Vec<&str> = lines.take_while(|l| !l.starts_with('#')).collect();
        assert!(section.iter().any(|l| l.trim() == size_line), "{size_line}");
        let rows: Vec<(usize, usize, String)> = section
            .iter()
            .filter(|l| l.starts_with('|'))
            .skip(2)
            .map(|l| {
                let c: Vec<&str> = l.trim().trim_matches('|').split('|').map(|c| c.trim().trim_matches('`')).collect();
                (c[0].parse().unwrap_or(usize::MAX), c[1].parse().unwrap_or(usize::MAX), c[2].to_owned())
            })
            .collect();
        let code: Vec<(usize, usize, String)> =
            GroundTruth::LAYOUT.fields.iter().map(|f| (f.offset, f.size, f.name.to_owned())).collect();
        assert_eq!(rows, code);
    }
}
