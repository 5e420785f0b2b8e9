//! lightseek's own state on `/diagnostics` (`diagnostic_msgs/DiagnosticArray`, the ROS
//! convention for a robot's status): the operating mode, found, the gradient estimate, the
//! dither amplitudes, the heading, the daemon's overruns, and the bridge's own counters. A
//! standard type, so `ros2 topic echo` and rqt_robot_monitor read it with no lightseek
//! package installed.

use lightseek_bus::{EscTelemetry, TelemetryFlags};

use crate::gate::GateCounters;
use crate::msg::builtin::{Header, Time};
use crate::msg::diagnostic::{DiagnosticArray, DiagnosticStatus, KeyValue};

/// Telemetry older than this is stale (the daemon ticks at 100 Hz).
pub const TELEMETRY_STALE_NS: u64 = 1_000_000_000;

/// What the status is made from.
#[derive(Debug, Clone, Copy)]
pub struct StateInputs<'a> {
    /// The daemon's operating mode by name (`seeking`, `paused`, ...; `unknown` before the
    /// first mode record).
    pub mode: &'a str,
    /// Why it is in that mode.
    pub cause: &'a str,
    /// The newest telemetry, if any.
    pub telemetry: Option<&'a EscTelemetry>,
    /// Monotonic now, to judge the telemetry's age.
    pub now_ns: u64,
    /// The `/cmd_vel` gate's counters.
    pub gate: GateCounters,
    /// `hardware_id`, e.g. the bus prefix.
    pub hardware_id: &'a str,
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue { key: key.to_owned(), value: value.to_string() }
}

/// The `/diagnostics` record.
pub fn diagnostics(i: &StateInputs<'_>, stamp: Time) -> DiagnosticArray {
    let mut values = vec![kv("mode", i.mode), kv("cause", i.cause)];
    let (level, message) = match i.telemetry {
        Some(t) if i.now_ns.saturating_sub(t.t_ns) < TELEMETRY_STALE_NS => {
            let flags = t.flags;
            let found = flags.contains(TelemetryFlags::SOURCE_FOUND);
            let stale = flags.contains(TelemetryFlags::STALE_INPUT);
            values.extend([
                kv("found", found),
                kv("light_stale", stale),
                kv("objective", t.f),
                kv("grad_x", t.grad_x),
                kv("grad_y", t.grad_y),
                kv("a_x", t.a_x),
                kv("a_y", t.a_y),
                kv("theta_rad", t.theta_rad),
                kv("tick", t.tick),
                kv("overruns", t.overruns),
            ]);
            if stale {
                (DiagnosticStatus::WARN, format!("{}: light input stale", i.mode))
            } else if found {
                (DiagnosticStatus::OK, format!("{}: source found", i.mode))
            } else {
                (DiagnosticStatus::OK, i.mode.to_owned())
            }
        }
        Some(_) => (DiagnosticStatus::STALE, "no telemetry from lightseekd for 1 s".to_owned()),
        None => (DiagnosticStatus::STALE, "no telemetry from lightseekd yet".to_owned()),
    };
    values.extend([
        kv("cmd_vel_accepted", i.gate.accepted),
        kv("cmd_vel_clamped", i.gate.clamped),
        kv("cmd_vel_refused_non_finite", i.gate.non_finite),
        kv("cmd_vel_refused_second_publisher", i.gate.second_publisher),
        kv("cmd_vel_refused_flood", i.gate.flood),
    ]);
    DiagnosticArray {
        header: Header { stamp, frame_id: String::new() },
        status: vec![DiagnosticStatus {
            level,
            name: "lightseek".to_owned(),
            message,
            hardware_id: i.hardware_id.to_owned(),
            values,
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value<'a>(a: &'a DiagnosticArray, key: &str) -> &'a str {
        a.status[0].values.iter().find(|kv| kv.key == key).map_or("", |kv| kv.value.as_str())
    }

    #[test]
    fn fresh_telemetry_is_reported() {
        let mut t = EscTelemetry::zeroed();
        t.t_ns = 10_000_000_000;
        t.grad_x = 12.5;
        t.a_y = 0.02;
        t.overruns = 3;
        t.flags = TelemetryFlags::SOURCE_FOUND;
        let i = StateInputs {
            mode: "found",
            cause: "source_found",
            telemetry: Some(&t),
            now_ns: 10_100_000_000,
            gate: GateCounters { flood: 7, ..GateCounters::default() },
            hardware_id: "lightseek",
        };
        let a = diagnostics(&i, Time::default());
        assert_eq!(a.status[0].level, DiagnosticStatus::OK);
        assert_eq!(a.status[0].message, "found: source found");
        assert_eq!(value(&a, "found"), "true");
        assert_eq!(value(&a, "grad_x"), "12.5");
        assert_eq!(value(&a, "a_y"), "0.02");
        assert_eq!(value(&a, "overruns"), "3");
        assert_eq!(value(&a, "cmd_vel_refused_flood"), "7");
    }

    #[test]
    fn old_or_missing_telemetry_is_stale() {
        let t = EscTelemetry::zeroed();
        let base = StateInputs {
            mode: "unknown",
            cause: "unset",
            telemetry: Some(&t),
            now_ns: 2_000_000_000,
            gate: GateCounters::default(),
            hardware_id: "",
        };
        assert_eq!(diagnostics(&base, Time::default()).status[0].level, DiagnosticStatus::STALE);
        let none = StateInputs { telemetry: None, ..base };
        assert_eq!(diagnostics(&none, Time::default()).status[0].level, DiagnosticStatus::STALE);
    }
}
