//! `LightSample`: one light-sensor reading, published by the sensor driver.

use crate::decl::*;

flags! {
    /// Condition bits of a [`LightSample`].
    LightFlags {
        /// First sample after the device reported a reset (banner or sequence restart): the
        /// daemon must not difference it against samples from before the reset.
        FIRST_AFTER_RESET = 0;
        /// `device_seq` skipped at least one value since the previous published sample.
        AFTER_GAP = 1;
    }
}

payload! {
    /// One reading of the light sensor, as parsed and validated by the sensor driver.
    ///
    /// `value` is the raw sensor value (never NaN: the driver drops those); the objective the
    /// controller maximizes (raw or log intensity) is derived in the daemon.
    pub struct LightSample as "lightseek::LightSample", 48 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per published sample, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the sample's line was read from the serial port.
        pub t_read_ns: u64 ["ns"],
        /// The device's own sample counter (wraps at 2^32).
        pub device_seq: u32 ["-"],
        /// The device's own clock in milliseconds (wraps at 2^32).
        pub device_ms: u32 ["ms"],
        /// Raw sensor value.
        pub value: f64 ["raw"],
        /// [`LightFlags`].
        pub flags: LightFlags ["bits"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
        /// CLOCK_MONOTONIC just before the driver handed the sample to the bus; with `t_read_ns`
        /// it splits sensor-to-wheel latency into its hops. 0 if the publisher does not stamp it.
        pub t_publish_ns: u64 ["ns"],
    }
}
