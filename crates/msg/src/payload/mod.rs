//! The payload types of every bus service.
//!
//! Each is declared once, with `payload!` (`crate::decl`): `#[repr(C)]`, fixed-size, no
//! implicit padding (explicit `_pad` fields, checked at compile time), starting with
//! `seq: u64` followed by a CLOCK_MONOTONIC nanosecond timestamp, and carrying an explicit,
//! language-neutral iceoryx2 type name so C/C++/Python peers can open the same service
//! (iceoryx2 compares type name, size and alignment). To add a field: add it to the
//! declaration (type and unit), fix the stated size, and add its row to docs/bus.md.

mod battery;
mod estimate;
mod fleet_peer;
mod ground_truth;
mod health;
mod light;
mod manual_command;
mod mode;
mod mode_request;
mod telemetry;
mod wheel_command;
mod wheel_state;

pub use battery::{BATTERY_PERIOD_NS, Battery};
pub use estimate::{EstimateFlags, GradientEstimate};
pub use fleet_peer::{FleetPeer, PeerFlags};
pub use ground_truth::GroundTruth;
pub use health::{HEALTH_COUNTERS, HEALTH_SILENCE_NS, Health, HealthState, ProcessKind, counters, fault};
pub use light::{LightFlags, LightSample};
pub use manual_command::{MANUAL_DEADMAN_NS, ManualCommand};
pub use mode::{MODE_PERIOD_NS, ModeCause, ModeState, OperatingMode, RequestResult};
pub use mode_request::{CommandSource, ModeAction, ModeRequest};
pub use telemetry::{EscTelemetry, TelemetryFlags};
pub use wheel_command::{CommandFlags, WheelCommand};
pub use wheel_state::{WheelState, WheelStateFlags};

use crate::layout::PayloadLayout;

/// Every payload layout on the bus, in the order docs/bus.md lists them.
pub const ALL_LAYOUTS: [&PayloadLayout; 11] = [
    &LightSample::LAYOUT,
    &WheelCommand::LAYOUT,
    &WheelState::LAYOUT,
    &EscTelemetry::LAYOUT,
    &Health::LAYOUT,
    &ModeState::LAYOUT,
    &ModeRequest::LAYOUT,
    &ManualCommand::LAYOUT,
    &Battery::LAYOUT,
    &GradientEstimate::LAYOUT,
    &FleetPeer::LAYOUT,
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::FieldLayout;
    use core::mem::size_of;

    #[test]
    fn mode_codes_round_trip_and_zero_is_unset() {
        for (i, m) in OperatingMode::ALL.iter().enumerate() {
            assert_eq!(m.code() as usize, i + 1);
            assert_eq!(OperatingMode::from_code(m.code()), Some(*m));
        }
        assert_eq!(OperatingMode::from_code(0), None);
        assert_eq!(OperatingMode::name_of(0), "unset");
        assert_eq!(OperatingMode::name_of(9), "unknown");
        assert_eq!(OperatingMode::Paused.name(), "paused");
        assert_eq!(ModeAction::from_code(3), Some(ModeAction::Resume));
        assert_eq!(CommandSource::name_of(2), "ros2");
        assert_eq!(ModeCause::name_of(4), "deadman");
        assert_eq!(RequestResult::from_code(2), Some(RequestResult::Unchanged));
        let r = ModeRequest::new(ModeAction::Pause, CommandSource::Cli, 7, 11);
        assert_eq!((r.action, r.source, r.request_id, r.t_ns), (2, 1, 7, 11));
        let m = ManualCommand::new(CommandSource::Ros2, 0.1, -0.5, 3);
        assert_eq!((m.source, m.linear_mps, m.angular_radps, m.t_ns), (2, 0.1, -0.5, 3));
        assert_eq!(ModeState::zeroed().operating_mode(), None);
        assert_eq!(MANUAL_DEADMAN_NS, 500_000_000);
        assert_eq!(BATTERY_PERIOD_NS, 1_000_000_000);
    }

    #[test]
    fn zeroed_equals_default_and_is_all_zero_bytes() {
        fn bytes_all_zero<T>(value: &T) -> bool {
            // SAFETY: reading a fully initialised, padding-free value as bytes.
            let bytes = unsafe { core::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) };
            bytes.iter().all(|b| *b == 0)
        }
        assert_eq!(LightSample::default(), LightSample::zeroed());
        assert_eq!(WheelCommand::default(), WheelCommand::zeroed());
        assert_eq!(WheelState::default(), WheelState::zeroed());
        assert_eq!(EscTelemetry::default(), EscTelemetry::zeroed());
        assert_eq!(Health::default(), Health::zeroed());
        assert!(bytes_all_zero(&LightSample::zeroed()));
        assert!(bytes_all_zero(&WheelCommand::zeroed()));
        assert!(bytes_all_zero(&WheelState::zeroed()));
        assert!(bytes_all_zero(&EscTelemetry::zeroed()));
        assert!(bytes_all_zero(&Health::zeroed()));
        assert!(bytes_all_zero(&ModeState::zeroed()));
        assert!(bytes_all_zero(&ModeRequest::zeroed()));
        assert!(bytes_all_zero(&ManualCommand::zeroed()));
        assert!(bytes_all_zero(&Battery::zeroed()));
        assert!(bytes_all_zero(&GradientEstimate::zeroed()));
        assert!(bytes_all_zero(&FleetPeer::zeroed()));
        assert_eq!(Battery::default(), Battery::zeroed());
        assert_eq!(ModeState::default(), ModeState::zeroed());
        assert_eq!(ModeRequest::default(), ModeRequest::zeroed());
        assert_eq!(ManualCommand::default(), ManualCommand::zeroed());
        assert!(WheelCommand::zeroed().is_zero_speed());
    }

    #[test]
    fn flags_debug_names_the_bits_and_shows_unknown_ones() {
        let f = TelemetryFlags::STALE_INPUT | TelemetryFlags::from_bits_retain(0x100);
        assert_eq!(format!("{f:?}"), "TelemetryFlags(STALE_INPUT | 0x100)");
        assert_eq!(format!("{:?}", CommandFlags::NONE), "CommandFlags(empty)");
        assert_eq!(
            format!("{:?}", WheelStateFlags::ALL),
            "WheelStateFlags(WATCHDOG_ZEROED | DEVICE_ERROR | TORQUE_OFF)"
        );
        assert_eq!(LightFlags::from_bits_retain(0x10).unknown_bits(), 0x10);
    }

    #[test]
    fn flag_bits_are_the_documented_values() {
        assert_eq!(LightFlags::FIRST_AFTER_RESET.bits(), 0x1);
        assert_eq!(LightFlags::AFTER_GAP.bits(), 0x2);
        assert_eq!(CommandFlags::STALE_INPUT.bits(), 0x1);
        assert_eq!(CommandFlags::FILTER_RESET.bits(), 0x2);
        assert_eq!(CommandFlags::SATURATED.bits(), 0x4);
        assert_eq!(CommandFlags::STOPPED.bits(), 0x8);
        assert_eq!(WheelStateFlags::WATCHDOG_ZEROED.bits(), 0x1);
        assert_eq!(WheelStateFlags::DEVICE_ERROR.bits(), 0x2);
        assert_eq!(WheelStateFlags::TORQUE_OFF.bits(), 0x4);
        assert_eq!(TelemetryFlags::GEKF_UPDATED.bits(), 0x10);
        assert_eq!(TelemetryFlags::OVERRUN.bits(), 0x20);
        // The daemon copies command flags into telemetry: the low four bits must agree.
        for (name, mask) in CommandFlags::NAMES {
            assert!(TelemetryFlags::NAMES.contains(&(name, *mask)), "TelemetryFlags lacks {name}={mask:#x}");
        }
    }

    #[test]
    fn process_and_state_codes_round_trip() {
        for (kind, code) in ProcessKind::ALL.iter().zip(1u32..) {
            assert_eq!(kind.code(), code);
            assert_eq!(ProcessKind::from_code(code), Some(*kind));
        }
        assert_eq!(ProcessKind::from_code(0), None);
        assert_eq!(ProcessKind::from_code(5), None);
        for code in 1..=4 {
            assert_eq!(HealthState::from_code(code).map(HealthState::code), Some(code));
        }
        assert_eq!(HealthState::from_code(0), None);
        let h = Health::new(ProcessKind::MotorBridge, HealthState::Degraded);
        assert_eq!((h.process, h.state), (3, 3));
        assert_eq!(h.process_kind(), Some(ProcessKind::MotorBridge));
        assert_eq!(h.health_state(), Some(HealthState::Degraded));
        assert_eq!(Health::zeroed().process_kind(), None);
        assert_eq!(fault::name(fault::INPUT_STALE), "input_stale");
        assert_eq!(fault::name(999), "unknown");
    }

    #[test]
    fn every_bus_layout_is_dense_and_starts_with_seq_then_a_timestamp() {
        for layout in ALL_LAYOUTS {
            assert!(layout.is_dense(), "{} has a gap", layout.type_name);
            assert_eq!(layout.fields[0], FieldLayout::new("seq", 0, 8, "uint64_t", "-"));
            let t = layout.fields[1];
            assert_eq!((t.offset, t.size, t.c_type, t.unit), (8, 8, "uint64_t", "ns"));
            assert!(t.name.starts_with("t_") && t.name.ends_with("_ns"), "{}", t.name);
            assert_eq!(layout.size % layout.align, 0);
            assert!(layout.type_name.starts_with("lightseek::"));
        }
    }
}
