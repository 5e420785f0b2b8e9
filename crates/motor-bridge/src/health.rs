//! The bridge's Health record: its counters in the slots docs/bus.md assigns, and the
//! state/fault it is in.

use lightseek_bus::payload::{HEALTH_COUNTERS, counters::motor_bridge as slot, fault};
use lightseek_bus::{Health, HealthState, ProcessKind};

use crate::link::{LinkError, LinkStats};

/// Counters the loop keeps (the link keeps its own failure counters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeCounters {
    /// Distinct commands written to the device.
    pub commands_applied: u64,
    /// Transitions from a fresh command to watchdog zero.
    pub watchdog_zeroings: u64,
    /// WheelState samples published.
    pub states_published: u64,
    /// Successful reopen + setup after the port was closed.
    pub reconnects: u64,
    /// Commands replaced by zero for a non-finite value.
    pub commands_rejected: u64,
}

/// The eight counter slots. `serial_errors` holds every device failure that is neither a
/// CRC error nor a timeout: I/O errors, malformed frames, wrong id, wrong length, status
/// error bytes.
pub fn counters(c: &BridgeCounters, link: &LinkStats) -> [u64; HEALTH_COUNTERS] {
    let mut out = [0u64; HEALTH_COUNTERS];
    out[slot::COMMANDS_APPLIED] = c.commands_applied;
    out[slot::WATCHDOG_ZEROINGS] = c.watchdog_zeroings;
    out[slot::SERIAL_ERRORS] = link.other_errors();
    out[slot::CRC_ERRORS] = link.crc_errors;
    out[slot::TIMEOUTS] = link.timeouts;
    out[slot::STATES_PUBLISHED] = c.states_published;
    out[slot::RECONNECTS] = c.reconnects;
    out[slot::COMMANDS_REJECTED] = c.commands_rejected;
    out
}

/// The fault code for a failed transaction.
pub fn fault_of(error: &LinkError) -> u32 {
    match error {
        LinkError::Io(_) => fault::DEVICE_DISCONNECTED,
        LinkError::Timeout { .. } => fault::DEVICE_TIMEOUT,
        _ => fault::DEVICE_PROTOCOL,
    }
}

/// What the bridge is doing, for the `state` and `fault` fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Status {
    /// Running, Degraded, ...
    pub state: HealthState,
    /// The fault code (`lightseek_bus::payload::fault`), `NONE` when running.
    pub fault: u32,
}

impl Status {
    /// Device trouble wins over stale input: it is what an operator must fix first.
    pub fn of(disconnected: bool, device_fault: Option<u32>, input_stale: bool) -> Self {
        let fault = if disconnected {
            fault::DEVICE_DISCONNECTED
        } else if let Some(f) = device_fault {
            f
        } else if input_stale {
            fault::INPUT_STALE
        } else {
            fault::NONE
        };
        let state = if fault == fault::NONE { HealthState::Running } else { HealthState::Degraded };
        Self { state, fault }
    }
}

/// A record ready to publish (the publisher sets `seq`).
pub fn record(status: Status, counters: [u64; HEALTH_COUNTERS], now_ns: u64) -> Health {
    let mut h = Health::new(ProcessKind::MotorBridge, status.state);
    h.t_ns = now_ns;
    h.fault = status.fault;
    h.counters = counters;
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_land_in_their_documented_slots() {
        let c = BridgeCounters {
            commands_applied: 1,
            watchdog_zeroings: 2,
            states_published: 6,
            reconnects: 7,
            commands_rejected: 8,
        };
        let l = LinkStats {
            sent: 100,
            io_errors: 1,
            timeouts: 5,
            crc_errors: 4,
            malformed: 1,
            wrong_id: 1,
            wrong_length: 0,
            status_errors: 0,
        };
        assert_eq!(counters(&c, &l), [1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(lightseek_bus::payload::counters::motor_bridge::NAMES[2], "SERIAL_ERRORS");
    }

    #[test]
    fn status_prefers_device_faults() {
        assert_eq!(Status::of(false, None, false), Status { state: HealthState::Running, fault: fault::NONE });
        assert_eq!(Status::of(false, None, true).fault, fault::INPUT_STALE);
        assert_eq!(Status::of(false, Some(fault::DEVICE_TIMEOUT), true).fault, fault::DEVICE_TIMEOUT);
        assert_eq!(Status::of(true, Some(fault::DEVICE_TIMEOUT), true).fault, fault::DEVICE_DISCONNECTED);
        assert_eq!(Status::of(true, None, false).state, HealthState::Degraded);
        assert_eq!(fault_of(&LinkError::Crc { id: 1 }), fault::DEVICE_PROTOCOL);
        let h = record(Status::of(false, None, false), [0; 8], 42);
        assert_eq!((h.process, h.state, h.t_ns), (3, 2, 42));
    }
}
