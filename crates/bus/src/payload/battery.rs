//! `Battery`: the OpenCR's battery reading, from the motor bridge (docs/ros2.md).

use iceoryx2::prelude::ZeroCopySend;

use crate::layout::{FieldLayout, PayloadLayout};

/// How often the motor bridge reads the battery and publishes it (the voltage moves over
/// minutes; one extra read per second costs the motor link nothing measurable).
pub const BATTERY_PERIOD_NS: u64 = 1_000_000_000;

/// The OpenCR's battery, on `<prefix>/battery`, published by the motor bridge about once a
/// second while it drives an OpenCR (an XL430 pair has no battery register, so nothing is
/// published then). The board's own registers: `battery_voltage` (42, V x 100) and
/// `battery_percentage` (46, % x 100, the firmware's estimate from the voltage).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::Battery")]
pub struct Battery {
    /// Publisher sequence number, +1 per record, starting at 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when the registers were read.
    pub t_ns: u64,
    /// Battery voltage.
    pub voltage_v: f64,
    /// The board's charge estimate, clamped to 0..100 by the motor bridge (the firmware's own
    /// mapping of 10.5-12.3 V to 0-100 does not clamp).
    pub charge_percent: f64,
}

const _: () = assert!(core::mem::size_of::<Battery>() == 32);
const _: () = assert!(core::mem::align_of::<Battery>() == 8);
const _: () = assert!(Battery::LAYOUT.is_dense());
const _: () = assert!(Battery::LAYOUT.size == core::mem::size_of::<Battery>());

impl Battery {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::Battery";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 32,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("voltage_v", 16, 8, "double", "V"),
            FieldLayout::new("charge_percent", 24, 8, "double", "%"),
        ],
    };

    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self { seq: 0, t_ns: 0, voltage_v: 0.0, charge_percent: 0.0 }
    }
}

impl Default for Battery {
    fn default() -> Self {
        Self::zeroed()
    }
}
