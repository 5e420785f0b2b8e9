//! Stage 4 of the tick: whether it drives. Stale input stops it before the estimator; after
//! the estimator, a filter fault (a faulted measurement, or a divergence the controller caught)
//! stops it, and so does a demand the drive cannot use. Only a tick that passes all three
//! commands motion; every other commands zero with the reason in its flags.

use lightseek_core::EscOutput;

use crate::config::DriveConfig;
use crate::tick::drive::{self, Drive};

/// The estimator's step and its reset count (telemetry reports both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Estimate {
    /// What the controller's step gave.
    pub(crate) esc: EscOutput,
    /// The controller's filter resets so far.
    pub(crate) filter_resets: u64,
}

/// What a tick does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Decision {
    /// Stale or frozen input: nothing measured, zero; the amplitudes are still reported.
    Stale {
        /// The controller's amplitudes.
        amplitudes: [f64; 2],
    },
    /// A measurement or the filters faulted (they were reset): zero.
    FilterFault(Estimate),
    /// The drive cannot use the demand (non-finite, refused): zero.
    Refused(Estimate),
    /// Drive the demand.
    Drive(Estimate, Drive),
}

/// The decision after the estimator, with the demand mapped for `drive` at `theta_rad`.
pub(crate) fn decide(estimate: Estimate, drive: &DriveConfig, theta_rad: f64) -> Decision {
    let esc = &estimate.esc;
    if esc.flags.fault {
        return Decision::FilterFault(estimate);
    }
    match drive::map(drive, esc.ux_mps, esc.uy_mps, theta_rad) {
        Some(d) => Decision::Drive(estimate, d),
        None => Decision::Refused(estimate),
    }
}

#[cfg(test)]
mod tests {
    use lightseek_core::TickFlags;

    use super::*;

    fn estimate(ux_mps: f64, fault: bool) -> Estimate {
        let flags = TickFlags { fault, ..TickFlags::default() };
        Estimate { esc: EscOutput { ux_mps, uy_mps: 0.05, flags, ..EscOutput::default() }, filter_resets: 2 }
    }

    #[test]
    fn a_fault_stops_before_the_drive_is_asked() {
        // Even a demand the drive would take.
        let e = estimate(0.1, true);
        assert_eq!(decide(e, &DriveConfig::TB3_BURGER, 0.0), Decision::FilterFault(e));
        assert_eq!(decide(e, &DriveConfig::Holonomic {}, 0.0), Decision::FilterFault(e));
    }

    #[test]
    fn an_unusable_demand_is_refused_and_a_usable_one_driven() {
        // (NaN is not equal to itself: match instead of compare.)
        let e = estimate(f64::NAN, false);
        assert!(matches!(decide(e, &DriveConfig::Holonomic {}, 0.0), Decision::Refused(r) if r.filter_resets == 2));
        assert!(matches!(decide(e, &DriveConfig::TB3_BURGER, 0.0), Decision::Refused(r) if r.esc.ux_mps.is_nan()));
        let e = estimate(0.1, false);
        assert_eq!(decide(e, &DriveConfig::Holonomic {}, 0.0), Decision::Drive(e, Drive::Point));
        match decide(e, &DriveConfig::TB3_BURGER, 0.0) {
            Decision::Drive(got, Drive::Wheels(c)) => {
                assert_eq!(got, e);
                // (0.1, 0.05) at heading 0, 0.1 m ahead: 0.1 m/s and 0.5 rad/s.
                assert!((c.twist.linear_mps - 0.1).abs() < 1e-15, "{:?}", c.twist);
                assert!((c.twist.angular_radps - 0.5).abs() < 1e-12, "{:?}", c.twist);
            }
            other => panic!("{other:?}"),
        }
    }
}
