//! `EscTelemetry`: the controller's internal state once per tick, for logs, plots and tests.

use crate::decl::*;

flags! {
    /// Condition bits of an [`EscTelemetry`]; bits 0-3 equal
    /// [`CommandFlags`](crate::payload::CommandFlags).
    TelemetryFlags {
        /// Light input stale or missing; the command of this tick is zero.
        STALE_INPUT = 0;
        /// Estimator/filters reset this tick.
        FILTER_RESET = 1;
        /// The planar velocity was saturated this tick.
        SATURATED = 2;
        /// The daemon is deliberately commanding zero.
        STOPPED = 3;
        /// A new light sample arrived and the GEKF measurement update ran this tick.
        GEKF_UPDATED = 4;
        /// This tick started after its deadline (at least one period was missed before it).
        OVERRUN = 5;
        /// The controller found the source: its dither died out and its gradient estimate is
        /// small, so it stands still; cleared when it resumes seeking (the light changed) or
        /// the input goes stale.
        SOURCE_FOUND = 6;
        /// The light publisher left or was found dead (its iceoryx2 event) and no sample
        /// read after that has arrived: the daemon commands zero (STALE_INPUT too) whatever
        /// the controller computed. Replay re-applies it from this bit.
        LIGHT_GONE = 7;
    }
}

payload! {
    /// Extremum-seeking controller state after one tick.
    ///
    /// The objective `f` is in the objective's own unit (raw sensor value, or its natural log
    /// when the log objective is selected), written `obj` below.
    pub struct EscTelemetry as "lightseek::EscTelemetry", 192 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the record was published.
        pub t_ns: u64 ["ns"],
        /// Tick index since the daemon started (0-based, counts missed ticks too).
        pub tick: u64 ["-"],
        /// `t_read_ns` of the newest light sample used; 0 if none.
        pub t_sample_ns: u64 ["ns"],
        /// Measured objective.
        pub f: f64 ["obj"],
        /// Objective after the x-channel high-pass filter (`f` if disabled).
        pub fx: f64 ["obj"],
        /// Objective after the y-channel high-pass filter (`f` if disabled).
        pub fy: f64 ["obj"],
        /// Dither amplitude, x channel.
        pub a_x: f64 ["m/s^0.5"],
        /// Dither amplitude, y channel.
        pub a_y: f64 ["m/s^0.5"],
        /// GEKF gradient estimate, x component.
        pub grad_x: f64 ["obj/m"],
        /// GEKF gradient estimate, y component.
        pub grad_y: f64 ["obj/m"],
        /// Amplitude target `alpha |grad_x|`.
        pub j_x: f64 ["m/s^0.5"],
        /// Amplitude target `alpha |grad_y|`.
        pub j_y: f64 ["m/s^0.5"],
        /// Commanded planar velocity of the sensor point, x (world frame), after saturation.
        pub ux_mps: f64 ["m/s"],
        /// Commanded planar velocity of the sensor point, y (world frame), after saturation.
        pub uy_mps: f64 ["m/s"],
        /// Heading estimate used for the offset-point transform.
        pub theta_rad: f64 ["rad"],
        /// Overruns (missed deadlines) since start.
        pub overruns: u64 ["-"],
        /// Filter resets since start.
        pub filter_resets: u32 ["-"],
        /// [`TelemetryFlags`].
        pub flags: TelemetryFlags ["bits"],
        /// CPU time of this tick's control step.
        pub tick_cost_ns: u64 ["ns"],
        /// CLOCK_MONOTONIC of t = 0 of the controller's clock (the dither's phase origin).
        pub t0_ns: u64 ["ns"],
        /// `seq` of the newest light sample handed to this tick; 0 if it was handed none.
        pub light_seq: u64 ["-"],
        /// `seq` of the wheel state handed to this tick (the newest received); 0 if none yet.
        pub wheel_seq: u64 ["-"],
        /// How many light samples this tick was handed (every one since the last tick).
        pub light_count: u32 ["-"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
        /// CLOCK_MONOTONIC start of the tick (the `t_tick_ns` of its command).
        pub t_tick_ns: u64 ["ns"],
    }
}

impl EscTelemetry {
    /// Writes what the tick was handed (its start, its clock origin, the light samples, the
    /// wheel state), so that a recording can feed a replay exactly the same inputs.
    pub fn set_tick_inputs(
        &mut self,
        t_tick_ns: u64,
        t0_ns: u64,
        light: &[crate::payload::LightSample],
        wheels: Option<&crate::payload::WheelState>,
    ) {
        self.t_tick_ns = t_tick_ns;
        self.t0_ns = t0_ns;
        self.light_seq = light.last().map_or(0, |s| s.seq);
        self.wheel_seq = wheels.map_or(0, |w| w.seq);
        self.light_count = u32::try_from(light.len()).unwrap_or(u32::MAX);
    }
}
