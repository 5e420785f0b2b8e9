//! The driver's own counters and how they fill the `Health` record's sensor-driver slots.

use lightseek_bus::payload::counters::sensor_driver as slot;
use lightseek_bus::payload::{HEALTH_COUNTERS, fault};
use lightseek_bus::{Health, HealthState, ProcessKind};
use lightseek_lux::ParserStats;

/// Counters the parser does not keep. All only grow.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DriverCounters {
    /// Samples delivered to the bus.
    pub samples_published: u64,
    /// Of those, samples published with `AFTER_GAP`.
    pub gap_samples: u64,
    /// Samples the bus refused.
    pub publish_errors: u64,
    /// Successful opens after a lost link (the first open is not a reconnect).
    pub reconnects: u64,
    /// Reads that failed (each one drops the link).
    pub read_errors: u64,
    /// Successful opens, the first included.
    pub opens: u64,
}

/// The eight sensor-driver counter slots (see `counters::sensor_driver`):
/// `BAD_LINE` sums garbage, overlong, malformed and duplicate lines; `BAD_VALUE` sums
/// non-finite and out-of-range values; `DEVICE_RESETS` counts banner and sequence resets.
pub fn counter_slots(driver: &DriverCounters, parser: &ParserStats) -> [u64; HEALTH_COUNTERS] {
    let mut c = [0u64; HEALTH_COUNTERS];
    let sum = |xs: &[u64]| xs.iter().fold(0u64, |acc, x| acc.saturating_add(*x));
    let mut set = |i: usize, v: u64| {
        if let Some(s) = c.get_mut(i) {
            *s = v;
        }
    };
    set(slot::SAMPLES_PUBLISHED, driver.samples_published);
    set(slot::BAD_CHECKSUM, parser.bad_checksum);
    set(slot::BAD_LINE, sum(&[parser.garbage, parser.overlong, parser.malformed, parser.duplicate]));
    set(slot::BAD_VALUE, sum(&[parser.non_finite, parser.out_of_range]));
    set(slot::GAPS, driver.gap_samples);
    set(slot::DEVICE_RESETS, parser.resets());
    set(slot::RECONNECTS, driver.reconnects);
    set(slot::READ_ERRORS, driver.read_errors);
    c
}

/// Where the driver stands, for the `state` and `fault` fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkState {
    /// Before the first open attempt.
    Starting,
    /// Port open.
    Connected,
    /// Port open, but no valid sample for [`crate::driver::SILENT_AFTER_NS`] (3 s after the
    /// open or a boot banner): the board is hung, or sends only garbage or error lines.
    Silent,
    /// Port missing or lost; retrying.
    Disconnected,
    /// Shutting down.
    Stopping,
}

impl LinkState {
    /// Health `state` and `fault` codes.
    pub fn codes(self) -> (HealthState, u32) {
        match self {
            Self::Starting => (HealthState::Starting, fault::NONE),
            Self::Connected => (HealthState::Running, fault::NONE),
            Self::Silent => (HealthState::Degraded, fault::DEVICE_TIMEOUT),
            Self::Disconnected => (HealthState::Degraded, fault::DEVICE_DISCONNECTED),
            Self::Stopping => (HealthState::Stopping, fault::NONE),
        }
    }
}

/// One record (`seq` 0: the publisher numbers it).
pub fn health_record(state: LinkState, t_ns: u64, driver: &DriverCounters, parser: &ParserStats) -> Health {
    let (health_state, fault) = state.codes();
    let mut h = Health::new(ProcessKind::SensorDriver, health_state);
    h.t_ns = t_ns;
    h.fault = fault;
    h.counters = counter_slots(driver, parser);
    h
}
