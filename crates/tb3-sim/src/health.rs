//! The simulator's `Health` record (ProcessKind::Sim), built from its counters.

use lightseek_bus::payload::counters::sim;
use lightseek_bus::payload::fault;
use lightseek_bus::{Health, HealthState, ProcessKind};

/// Running totals the simulator reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SimCounters {
    /// Physics steps taken.
    pub world_steps: u64,
    /// Light lines queued for a reader.
    pub sensor_lines_sent: u64,
    /// Dynamixel instruction packets handled.
    pub dxl_packets: u64,
    /// Instruction packets received with a bad CRC.
    pub dxl_crc_errors: u64,
    /// Motor watchdog zeroings (OpenCR heartbeat or XL430 bus watchdog).
    pub heartbeat_timeouts: u64,
    /// Faults of the schedule that started.
    pub faults_injected: u64,
}

/// A record for `state` at `t_ns`. While an injected `disconnect` has the light port
/// unplugged the simulator reports itself Degraded with `device_disconnected`, so a status
/// tool shows the fault the run is exercising.
pub(crate) fn record(state: HealthState, light_plugged: bool, t_ns: u64, c: &SimCounters) -> Health {
    let degraded = state == HealthState::Running && !light_plugged;
    let mut h = Health::new(ProcessKind::Sim, if degraded { HealthState::Degraded } else { state });
    if degraded {
        h.fault = fault::DEVICE_DISCONNECTED;
    }
    h.t_ns = t_ns;
    h.counters[sim::WORLD_STEPS] = c.world_steps;
    h.counters[sim::SENSOR_LINES_SENT] = c.sensor_lines_sent;
    h.counters[sim::DXL_PACKETS] = c.dxl_packets;
    h.counters[sim::DXL_CRC_ERRORS] = c.dxl_crc_errors;
    h.counters[sim::HEARTBEAT_TIMEOUTS] = c.heartbeat_timeouts;
    h.counters[sim::FAULTS_INJECTED] = c.faults_injected;
    h
}
