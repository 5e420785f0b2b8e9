//! lightseek's own state on `/diagnostics` (`diagnostic_msgs/DiagnosticArray`, the ROS
//! convention for a robot's status): the operating mode, found, the gradient estimate, the
//! dither amplitudes, the heading, the daemon's overruns, and the bridge's own counters. A
//! standard type, so `ros2 topic echo` and rqt_robot_monitor read it with no lightseek
//! package installed.
//!
//! The controller publishes telemetry only while it runs (seeking, found); paused and manual
//! have none, so the daemon's liveness there is its mode record (10 Hz): a fresh one saying
//! paused or manual is OK, whatever the telemetry's age.

use lightseek_bus::payload::{ModeCause, ModeState, OperatingMode};
use lightseek_bus::{EscTelemetry, TelemetryFlags};

use crate::gate::GateCounters;
use crate::msg::builtin::{Header, Time};
use crate::msg::diagnostic::{DiagnosticArray, DiagnosticStatus, KeyValue};

/// Telemetry older than this is stale (the daemon ticks at 100 Hz).
pub const TELEMETRY_STALE_NS: u64 = 1_000_000_000;
/// A mode record older than this is stale (the daemon publishes one every 100 ms).
pub const MODE_STALE_NS: u64 = 1_000_000_000;

/// What the status is made from.
#[derive(Debug, Clone, Copy)]
pub struct StateInputs<'a> {
    /// The daemon's newest mode record, if any.
    pub mode: Option<&'a ModeState>,
    /// The newest telemetry, if any.
    pub telemetry: Option<&'a EscTelemetry>,
    /// Monotonic now, to judge the mode record's and the telemetry's age.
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
    let (mode, cause) = match i.mode {
        Some(m) => (OperatingMode::name_of(m.mode), ModeCause::name_of(m.cause)),
        None => ("unknown", "unset"),
    };
    let mut values = vec![kv("mode", mode), kv("cause", cause)];
    let telemetry = i.telemetry.filter(|t| i.now_ns.saturating_sub(t.t_ns) < TELEMETRY_STALE_NS);
    if let Some(t) = telemetry {
        values.extend([
            kv("found", t.flags.contains(TelemetryFlags::SOURCE_FOUND)),
            kv("light_stale", t.flags.contains(TelemetryFlags::STALE_INPUT)),
            kv("objective", t.f),
            kv("grad_x", t.grad_x),
            kv("grad_y", t.grad_y),
            kv("a_x", t.a_x),
            kv("a_y", t.a_y),
            kv("theta_rad", t.theta_rad),
            kv("tick", t.tick),
            kv("overruns", t.overruns),
        ]);
    }
    let fresh_mode = i.mode.filter(|m| i.now_ns.saturating_sub(m.t_ns) < MODE_STALE_NS);
    let (level, message) = match (i.mode, fresh_mode.map(ModeState::operating_mode)) {
        (None, _) => (DiagnosticStatus::STALE, "no mode record from lightseekd yet".to_owned()),
        (Some(_), None) => (DiagnosticStatus::STALE, format!("{mode}: no mode record from lightseekd for 1 s")),
        // The controller does not run, so no telemetry is expected: the fresh mode record is
        // the daemon's sign of life.
        (_, Some(Some(OperatingMode::Paused | OperatingMode::Manual))) => (DiagnosticStatus::OK, mode.to_owned()),
        // Seeking or found (or a mode this version does not know): the controller runs.
        (_, Some(_)) => match telemetry {
            Some(t) if t.flags.contains(TelemetryFlags::STALE_INPUT) => {
                (DiagnosticStatus::WARN, format!("{mode}: light input stale"))
            }
            Some(t) if t.flags.contains(TelemetryFlags::SOURCE_FOUND) => {
                (DiagnosticStatus::OK, format!("{mode}: source found"))
            }
            Some(_) => (DiagnosticStatus::OK, mode.to_owned()),
            None if i.telemetry.is_some() => {
                (DiagnosticStatus::STALE, format!("{mode}: no telemetry from lightseekd for 1 s"))
            }
            None => (DiagnosticStatus::STALE, format!("{mode}: no telemetry from lightseekd yet")),
        },
    };
    values.extend([
        kv("cmd_vel_accepted", i.gate.accepted),
        kv("cmd_vel_clamped", i.gate.clamped),
        kv("cmd_vel_refused_non_finite", i.gate.non_finite),
        kv("cmd_vel_refused_second_publisher", i.gate.second_publisher),
        kv("cmd_vel_refused_flood", i.gate.flood),
        kv("cmd_vel_refused_old_stamp", i.gate.old_stamp),
        kv("cmd_vel_refused_future_stamp", i.gate.future_stamp),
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

    const S: u64 = 1_000_000_000;
    const MS: u64 = 1_000_000;

    fn value<'a>(a: &'a DiagnosticArray, key: &str) -> &'a str {
        a.status[0].values.iter().find(|kv| kv.key == key).map_or("", |kv| kv.value.as_str())
    }

    fn mode(m: OperatingMode, cause: ModeCause, t_ns: u64) -> ModeState {
        ModeState { t_ns, mode: m.code(), cause: cause.code(), ..ModeState::zeroed() }
    }

    fn inputs<'a>(mode: Option<&'a ModeState>, telemetry: Option<&'a EscTelemetry>, now_ns: u64) -> StateInputs<'a> {
        StateInputs { mode, telemetry, now_ns, gate: GateCounters::default(), hardware_id: "lightseek" }
    }

    fn status(i: &StateInputs<'_>) -> (u8, String) {
        let a = diagnostics(i, Time::default());
        (a.status[0].level, a.status[0].message.clone())
    }

    #[test]
    fn fresh_telemetry_is_reported() {
        let mut t = EscTelemetry::zeroed();
        t.t_ns = 10 * S;
        t.grad_x = 12.5;
        t.a_y = 0.02;
        t.overruns = 3;
        t.flags = TelemetryFlags::SOURCE_FOUND;
        let m = mode(OperatingMode::Found, ModeCause::SourceFound, 10 * S + 50 * MS);
        let i = StateInputs {
            gate: GateCounters { flood: 7, ..GateCounters::default() },
            ..inputs(Some(&m), Some(&t), 10 * S + 100 * MS)
        };
        let a = diagnostics(&i, Time::default());
        assert_eq!(a.status[0].level, DiagnosticStatus::OK);
        assert_eq!(a.status[0].message, "found: source found");
        assert_eq!(value(&a, "mode"), "found");
        assert_eq!(value(&a, "cause"), "source_found");
        assert_eq!(value(&a, "found"), "true");
        assert_eq!(value(&a, "grad_x"), "12.5");
        assert_eq!(value(&a, "a_y"), "0.02");
        assert_eq!(value(&a, "overruns"), "3");
        assert_eq!(value(&a, "cmd_vel_refused_flood"), "7");
    }

    #[test]
    fn paused_or_manual_with_a_fresh_mode_record_is_ok_without_telemetry() {
        // The shipped boot: paused since the daemon's start, mode records at 10 Hz, no
        // telemetry ever. Before the fix: STALE "no telemetry from lightseekd yet".
        let now = 600 * S;
        let paused = mode(OperatingMode::Paused, ModeCause::Boot, now - 100 * MS);
        assert_eq!(status(&inputs(Some(&paused), None, now)), (DiagnosticStatus::OK, "paused".to_owned()));
        // Paused after a seek: the last telemetry is 60 s old.
        let mut old = EscTelemetry::zeroed();
        old.t_ns = now - 60 * S;
        assert_eq!(status(&inputs(Some(&paused), Some(&old), now)), (DiagnosticStatus::OK, "paused".to_owned()));
        let a = diagnostics(&inputs(Some(&paused), Some(&old), now), Time::default());
        assert_eq!(value(&a, "grad_x"), "", "60 s old telemetry is not reported as current");
        // Teleop: manual, record 999 ms old (just under the 1 s limit).
        let manual = mode(OperatingMode::Manual, ModeCause::ManualCommand, now - 999 * MS);
        assert_eq!(status(&inputs(Some(&manual), Some(&old), now)), (DiagnosticStatus::OK, "manual".to_owned()));
    }

    #[test]
    fn a_stale_mode_record_is_stale_whatever_the_mode() {
        let now = 600 * S;
        // Paused, but the last record is 1 s old (10 missed at 10 Hz): the daemon is gone.
        let paused = mode(OperatingMode::Paused, ModeCause::Boot, now - S);
        assert_eq!(
            status(&inputs(Some(&paused), None, now)),
            (DiagnosticStatus::STALE, "paused: no mode record from lightseekd for 1 s".to_owned())
        );
        // Fresh telemetry does not stand in for the mode record.
        let mut t = EscTelemetry::zeroed();
        t.t_ns = now - 10 * MS;
        let seeking = mode(OperatingMode::Seeking, ModeCause::Request, now - 5 * S);
        assert_eq!(status(&inputs(Some(&seeking), Some(&t), now)).0, DiagnosticStatus::STALE);
        assert_eq!(
            status(&inputs(None, Some(&t), now)),
            (DiagnosticStatus::STALE, "no mode record from lightseekd yet".to_owned())
        );
    }

    #[test]
    fn seeking_needs_fresh_telemetry() {
        let now = 600 * S;
        let seeking = mode(OperatingMode::Seeking, ModeCause::Request, now - 50 * MS);
        let mut t = EscTelemetry::zeroed();
        t.t_ns = now - 10 * MS;
        assert_eq!(status(&inputs(Some(&seeking), Some(&t), now)), (DiagnosticStatus::OK, "seeking".to_owned()));
        t.flags = TelemetryFlags::STALE_INPUT;
        assert_eq!(
            status(&inputs(Some(&seeking), Some(&t), now)),
            (DiagnosticStatus::WARN, "seeking: light input stale".to_owned())
        );
        // Telemetry 1 s old while the mode record is fresh: the controller stopped.
        t.t_ns = now - S;
        assert_eq!(
            status(&inputs(Some(&seeking), Some(&t), now)),
            (DiagnosticStatus::STALE, "seeking: no telemetry from lightseekd for 1 s".to_owned())
        );
        let found = mode(OperatingMode::Found, ModeCause::SourceFound, now - 50 * MS);
        assert_eq!(
            status(&inputs(Some(&found), None, now)),
            (DiagnosticStatus::STALE, "found: no telemetry from lightseekd yet".to_owned())
        );
    }
}
