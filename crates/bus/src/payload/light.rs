//! `LightSample`: one light-sensor reading, published by the sensor driver.

use iceoryx2::prelude::ZeroCopySend;

use crate::flags::bus_flags;
use crate::layout::{FieldLayout, PayloadLayout};

bus_flags! {
    /// Condition bits of a [`LightSample`].
    LightFlags {
        /// First sample after the device reported a reset (banner or sequence restart): the
        /// daemon must not difference it against samples from before the reset.
        FIRST_AFTER_RESET = 0;
        /// `device_seq` skipped at least one value since the previous published sample.
        AFTER_GAP = 1;
    }
}

/// One reading of the light sensor, as parsed and validated by the sensor driver.
///
/// `value` is the raw sensor value (never NaN: the driver drops those); the objective the
/// controller maximizes (raw or log intensity) is derived in the daemon.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::LightSample")]
pub struct LightSample {
    /// Publisher sequence number, +1 per published sample, starting at 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when the sample's line was read from the serial port.
    pub t_read_ns: u64,
    /// The device's own sample counter (wraps at 2^32).
    pub device_seq: u32,
    /// The device's own clock in milliseconds (wraps at 2^32).
    pub device_ms: u32,
    /// Raw sensor value.
    pub value: f64,
    /// [`LightFlags`].
    pub flags: LightFlags,
    /// Explicit padding to the 8-byte alignment; always 0.
    pub _pad: u32,
    /// CLOCK_MONOTONIC just before the driver handed the sample to the bus; with `t_read_ns`
    /// it splits sensor-to-wheel latency into its hops. 0 if the publisher does not stamp it.
    pub t_publish_ns: u64,
}

const _: () = assert!(core::mem::size_of::<LightSample>() == 48);
const _: () = assert!(core::mem::align_of::<LightSample>() == 8);
const _: () = assert!(LightSample::LAYOUT.is_dense());
const _: () = assert!(LightSample::LAYOUT.size == core::mem::size_of::<LightSample>());

impl LightSample {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::LightSample";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 48,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_read_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("device_seq", 16, 4, "uint32_t", "-"),
            FieldLayout::new("device_ms", 20, 4, "uint32_t", "ms"),
            FieldLayout::new("value", 24, 8, "double", "raw"),
            FieldLayout::new("flags", 32, 4, "uint32_t", "bits"),
            FieldLayout::new("_pad", 36, 4, "uint32_t", "-"),
            FieldLayout::new("t_publish_ns", 40, 8, "uint64_t", "ns"),
        ],
    };

    /// All fields zero.
    pub const fn zeroed() -> Self {
        Self {
            seq: 0,
            t_read_ns: 0,
            device_seq: 0,
            device_ms: 0,
            value: 0.0,
            flags: LightFlags::NONE,
            _pad: 0,
            t_publish_ns: 0,
        }
    }
}

impl Default for LightSample {
    fn default() -> Self {
        Self::zeroed()
    }
}
