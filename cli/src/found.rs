//! "Found": the controller's `SOURCE_FOUND` telemetry bit (docs/bus.md) as `lightseek status`
//! shows it (the lab's demo summarises it over a run: lab/src/found.rs).

use lightseek_bus::{EscTelemetry, TelemetryFlags};

/// The seeking state of the latest telemetry, for `lightseek status`.
pub(crate) fn status_text(t: &EscTelemetry) -> &'static str {
    if t.flags.contains(TelemetryFlags::SOURCE_FOUND) {
        "source FOUND (standing still)"
    } else if t.flags.contains(TelemetryFlags::STALE_INPUT) {
        "stopped: light input stale"
    } else {
        "seeking"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tel(t_ns: u64, found: bool) -> EscTelemetry {
        let mut t = EscTelemetry::zeroed();
        t.t_ns = t_ns;
        if found {
            t.flags.insert(TelemetryFlags::SOURCE_FOUND);
        }
        t
    }

    #[test]
    fn status_names_found_stale_and_seeking() {
        assert_eq!(status_text(&tel(0, true)), "source FOUND (standing still)");
        assert_eq!(status_text(&tel(0, false)), "seeking");
        let mut stale = tel(0, false);
        stale.flags.insert(TelemetryFlags::STALE_INPUT);
        assert_eq!(status_text(&stale), "stopped: light input stale");
    }
}
