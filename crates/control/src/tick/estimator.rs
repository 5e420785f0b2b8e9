//! Stage 3 of the tick: the estimator. Each new sample is measured at its own read time (and,
//! for the displacement model, where the sensor point was then), so a sensor faster than the
//! loop loses nothing; then the controller steps once at the tick's time.

use lightseek_core::{Assist, Esc, EscFault, EscOutput, Measurement, TickFlags};

use crate::reading::LightReading;

/// Seconds from `t0_ns` (the controller's t = 0) to `ns`; 0 before it.
pub(crate) fn secs(ns: u64, t0_ns: u64) -> f64 {
    ns.saturating_sub(t0_ns) as f64 * 1e-9
}

/// Measures each of `samples` (the tick's new ones, oldest first), then steps the controller
/// at `now_ns`. `point_at` says where the sensor point was at a read time. A faulted
/// measurement (non-finite value or filter divergence) makes it a fault tick: the filters were
/// reset, later samples re-anchor them, and the tick commands zero. `assist` gives the fleet's
/// gradient for the approach from the controller after its measurements (`None`: its own).
pub(crate) fn estimate(
    esc: &mut Esc,
    samples: impl Iterator<Item = LightReading>,
    point_at: impl Fn(u64) -> Option<[f64; 2]>,
    assist: impl FnOnce(&Esc) -> Option<Assist>,
    t0_ns: u64,
    now_ns: u64,
) -> EscOutput {
    let mut flags = TickFlags::default();
    for s in samples {
        if s.first_after_reset {
            // The device restarted: do not difference against samples from before.
            esc.reset_filters();
        }
        let m = Measurement { t_s: secs(s.t_read_ns, t0_ns), value: s.value_raw };
        match esc.measure_at(m, point_at(s.t_read_ns)) {
            Ok(o) => flags.gekf_updated |= o.gekf_updated,
            Err(EscFault) => flags.fault = true,
        }
    }
    if flags.fault {
        esc.fault_tick()
    } else {
        let assist = assist(esc);
        esc.advance_with(secs(now_ns, t0_ns), flags, assist.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;

    use super::*;
    use crate::presets;

    const T0_NS: u64 = 1_000_000_000;

    fn esc() -> Esc {
        presets::load_controller("seed-sim").unwrap().validate().unwrap().new_esc()
    }

    fn reading(seq: u64, t_ms: u64, value_raw: f64) -> LightReading {
        LightReading { seq, t_read_ns: T0_NS + t_ms * 1_000_000, value_raw, first_after_reset: false }
    }

    #[test]
    fn seconds_are_counted_from_t0_and_never_negative() {
        assert_eq!(secs(T0_NS + 1_500_000_000, T0_NS), 1.5);
        assert_eq!(secs(T0_NS + 10_000_000, T0_NS), 10_000_000.0 * 1e-9);
        assert_eq!(secs(5, T0_NS), 0.0);
    }

    #[test]
    fn each_sample_is_measured_where_and_when_it_was_read_then_one_step() {
        let mut e = esc();
        let asked = RefCell::new(Vec::new());
        let point_at = |t_ns: u64| {
            asked.borrow_mut().push(t_ns);
            Some([0.0, 0.0])
        };
        let samples = [reading(1, 10, 10.0), reading(2, 20, 10.1), reading(3, 30, 10.2)];
        let out = estimate(&mut e, samples.into_iter(), point_at, |_| None, T0_NS, T0_NS + 35_000_000);
        assert_eq!(*asked.borrow(), [T0_NS + 10_000_000, T0_NS + 20_000_000, T0_NS + 30_000_000]);
        assert_eq!((e.counters().measurements, e.counters().ticks), (3, 1));
        assert!(!out.flags.fault);
        // A tick without samples still steps.
        estimate(&mut e, std::iter::empty(), |_| None, |_| None, T0_NS, T0_NS + 45_000_000);
        assert_eq!((e.counters().measurements, e.counters().ticks), (3, 2));
    }

    #[test]
    fn a_non_finite_sample_makes_a_fault_tick_and_later_samples_still_count() {
        let mut e = esc();
        let a = e.amplitudes();
        let samples = [reading(1, 10, 10.0), reading(2, 20, f64::NAN), reading(3, 30, 10.2)];
        let out = estimate(&mut e, samples.into_iter(), |_| None, |_| None, T0_NS, T0_NS + 35_000_000);
        assert!(out.flags.fault);
        assert_eq!((out.ux_mps, out.uy_mps, out.a), (0.0, 0.0, a));
        let c = e.counters();
        assert_eq!((c.measurements, c.rejected_inputs, c.filter_resets, c.ticks), (2, 1, 1, 1));
    }

    #[test]
    fn a_device_reset_forgets_what_came_before() {
        // Measured after a reset, a sample gives what it gives a controller that never saw
        // the samples before it.
        let before = [reading(1, 10, 50.0), reading(2, 20, 60.0)];
        let mut after = reading(3, 30, 10.0);
        after.first_after_reset = true;
        let mut e = esc();
        let reset = estimate(&mut e, before.into_iter().chain([after]), |_| None, |_| None, T0_NS, T0_NS + 35_000_000);
        let mut fresh = esc();
        let new = estimate(&mut fresh, [after].into_iter(), |_| None, |_| None, T0_NS, T0_NS + 35_000_000);
        // The same numbers; only the tick's flag remembers that the samples before the reset
        // updated the filter.
        assert_eq!(EscOutput { flags: new.flags, ..reset }, new);
        assert!(reset.flags.gekf_updated && !new.flags.gekf_updated);
        assert_eq!(new.f, 10.0, "the linear objective of the last sample");
        // Without the flag the earlier samples count.
        after.first_after_reset = false;
        let mut e = esc();
        let kept = estimate(&mut e, before.into_iter().chain([after]), |_| None, |_| None, T0_NS, T0_NS + 35_000_000);
        assert_ne!(kept, new);
    }
}
