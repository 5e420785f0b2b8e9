//! `GradientEstimate`: what the fleet link shares of the controller (docs/fleet.md): its
//! odometry's sensor point, the newest reading, the gradient estimate and its covariance (the
//! telemetry carries the gradient but not how sure the filter is, nor the position).

use crate::decl::*;

flags! {
    /// Condition bits of a [`GradientEstimate`].
    EstimateFlags {
        /// The estimator ran this tick on fresh input and its covariance is finite: the
        /// estimate may be shared. Clear while the input is stale, after a filter reset until
        /// the next update, and before the first sample.
        VALID = 0;
        /// The controller reports the source found (telemetry's `SOURCE_FOUND`).
        SOURCE_FOUND = 1;
        /// The light input is stale (telemetry's `STALE_INPUT`).
        STALE_INPUT = 2;
    }
}

payload! {
    /// The controller's state a fleet link shares, after each tick, on `<prefix>/estimate`,
    /// published by the daemon: where its sensor point is by its own odometry, the newest
    /// reading, the gradient estimate and its covariance. Frame: the controller's (the
    /// odometry's, from (0, 0, 0) at the daemon's start; docs/derivation.md section 6), so a
    /// link that restarts finds the same frame at once.
    pub struct GradientEstimate as "lightseek::GradientEstimate", 120 bytes, derive(PartialEq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the record was published.
        pub t_ns: u64 ["ns"],
        /// `t_read_ns` of the newest light sample the estimate has seen; 0 if none.
        pub t_sample_ns: u64 ["ns"],
        /// CLOCK_MONOTONIC of t = 0 of the controller's clock: a new value is a daemon restart.
        pub t0_ns: u64 ["ns"],
        /// The sensor point by the controller's odometry, x.
        pub x_m: f64 ["m"],
        /// The sensor point by the controller's odometry, y.
        pub y_m: f64 ["m"],
        /// The odometry's heading.
        pub theta_rad: f64 ["rad"],
        /// The newest light sample's raw value.
        pub value_raw: f64 ["lx"],
        /// The objective at that sample (the raw value, or its log with the log objective).
        pub f: f64 ["obj"],
        /// Gradient of the objective, x.
        pub grad_x: f64 ["obj/m"],
        /// Gradient of the objective, y.
        pub grad_y: f64 ["obj/m"],
        /// The gradient's covariance, xx.
        pub p_xx: f64 ["obj^2/m^2"],
        /// The gradient's covariance, xy.
        pub p_xy: f64 ["obj^2/m^2"],
        /// The gradient's covariance, yy.
        pub p_yy: f64 ["obj^2/m^2"],
        /// [`EstimateFlags`].
        pub flags: EstimateFlags ["bits"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
    }
}
