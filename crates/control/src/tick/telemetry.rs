//! Stage 6 of the tick: its decision as the bus's wheel command and telemetry. The only stage
//! that writes bus payloads; every number it writes was computed by an earlier stage.

use lightseek_core::EscOutput;
use lightseek_msg::{CommandFlags, EscTelemetry, TelemetryFlags, WheelCommand};

use crate::tick::drive::Drive;
use crate::tick::faults::{Decision, Estimate};
use crate::tick::{PlanarDemand, TickOutput};

/// What every tick reports, whatever it decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    /// The tick's time.
    pub(crate) now_ns: u64,
    /// Read time of the tick's newest new sample; 0 if none.
    pub(crate) t_sample_ns: u64,
    /// Ticks run, this one included.
    pub(crate) tick: u64,
    /// The heading the demand was mapped with.
    pub(crate) theta_rad: f64,
    /// Stale went on or off this tick.
    pub(crate) stale_changed: Option<bool>,
}

/// The command, telemetry and demand for `decision`.
pub(crate) fn pack(frame: Frame, decision: &Decision) -> TickOutput {
    let mut out = framed(frame);
    match *decision {
        Decision::Stale { amplitudes } => {
            out.command.flags.insert(CommandFlags::STALE_INPUT);
            out.telemetry.flags.insert(TelemetryFlags::STALE_INPUT);
            (out.telemetry.a_x, out.telemetry.a_y) = (amplitudes[0], amplitudes[1]);
        }
        Decision::FilterFault(e) => {
            estimator_telemetry(&mut out.telemetry, &e);
            out.command.flags.insert(CommandFlags::FILTER_RESET);
            out.telemetry.flags.insert(TelemetryFlags::FILTER_RESET);
        }
        Decision::Refused(e) => {
            estimator_telemetry(&mut out.telemetry, &e);
            out.command.flags.insert(CommandFlags::FILTER_RESET);
        }
        Decision::Drive(e, d) => {
            estimator_telemetry(&mut out.telemetry, &e);
            driven(&mut out, &e.esc, d);
        }
    }
    out
}

/// A zero command and telemetry that carry the tick's frame.
fn framed(frame: Frame) -> TickOutput {
    let mut out = TickOutput {
        command: WheelCommand::zeroed(),
        telemetry: EscTelemetry::zeroed(),
        stale_changed: frame.stale_changed,
        planar: PlanarDemand::default(),
        demand_ratio: 0.0,
    };
    out.command.t_tick_ns = frame.now_ns;
    out.command.t_sample_ns = frame.t_sample_ns;
    out.telemetry.t_sample_ns = frame.t_sample_ns;
    out.telemetry.tick = frame.tick;
    out.telemetry.theta_rad = frame.theta_rad;
    out
}

/// The demand that is driven: the wheels' command (if any) and the planar demand.
fn driven(out: &mut TickOutput, esc: &EscOutput, drive: Drive) {
    if let Drive::Wheels(wheels) = drive {
        if wheels.scale < 1.0 {
            out.command.flags.insert(CommandFlags::SATURATED);
            out.telemetry.flags.insert(TelemetryFlags::SATURATED);
        }
        out.command.left_radps = wheels.wheels.left_radps;
        out.command.right_radps = wheels.wheels.right_radps;
        out.command.linear_mps = wheels.twist.linear_mps;
        out.command.angular_radps = wheels.twist.angular_radps;
        out.demand_ratio = wheels.demand_ratio;
    }
    (out.telemetry.ux_mps, out.telemetry.uy_mps) = (esc.ux_mps, esc.uy_mps);
    out.planar = PlanarDemand { ux_mps: esc.ux_mps, uy_mps: esc.uy_mps };
}

/// The controller's state, reported whenever the estimator ran.
fn estimator_telemetry(telemetry: &mut EscTelemetry, estimate: &Estimate) {
    let esc = &estimate.esc;
    if esc.flags.gekf_updated {
        telemetry.flags.insert(TelemetryFlags::GEKF_UPDATED);
    }
    if esc.flags.found {
        telemetry.flags.insert(TelemetryFlags::SOURCE_FOUND);
    }
    telemetry.f = esc.f;
    telemetry.fx = esc.fx;
    telemetry.fy = esc.fy;
    (telemetry.a_x, telemetry.a_y) = (esc.a[0], esc.a[1]);
    (telemetry.grad_x, telemetry.grad_y) = (esc.grad_hat[0], esc.grad_hat[1]);
    (telemetry.j_x, telemetry.j_y) = (esc.j[0], esc.j[1]);
    telemetry.filter_resets = u32::try_from(estimate.filter_resets).unwrap_or(u32::MAX);
}

#[cfg(test)]
mod tests {
    use lightseek_core::{DriveCommand, TickFlags, Twist, WheelSpeeds};

    use super::*;

    const FRAME: Frame = Frame { now_ns: 3_000, t_sample_ns: 2_500, tick: 7, theta_rad: 0.25, stale_changed: None };

    fn estimate(flags: TickFlags) -> Estimate {
        let esc = EscOutput {
            ux_mps: 0.12,
            uy_mps: -0.04,
            f: 4.6,
            fx: 0.01,
            fy: -0.02,
            a: [0.03, 0.04],
            grad_hat: [1.5, -0.5],
            j: [0.2, 0.1],
            flags,
        };
        Estimate { esc, filter_resets: 3 }
    }

    fn assert_estimator_fields(t: &EscTelemetry) {
        assert_eq!((t.f, t.fx, t.fy), (4.6, 0.01, -0.02));
        assert_eq!((t.a_x, t.a_y, t.grad_x, t.grad_y, t.j_x, t.j_y), (0.03, 0.04, 1.5, -0.5, 0.2, 0.1));
        assert_eq!(t.filter_resets, 3);
    }

    #[test]
    fn a_stale_tick_reports_its_frame_and_amplitudes_only() {
        let frame = Frame { stale_changed: Some(true), ..FRAME };
        let out = pack(frame, &Decision::Stale { amplitudes: [0.05, 0.06] });
        assert_eq!((out.command.t_tick_ns, out.command.t_sample_ns), (3_000, 2_500));
        assert!(out.command.is_zero_speed());
        assert_eq!(out.command.flags, CommandFlags::STALE_INPUT);
        assert_eq!(out.telemetry.flags, TelemetryFlags::STALE_INPUT);
        let t = &out.telemetry;
        assert_eq!((t.t_sample_ns, t.tick, t.theta_rad), (2_500, 7, 0.25));
        assert_eq!((t.a_x, t.a_y, t.f, t.filter_resets), (0.05, 0.06, 0.0, 0));
        assert_eq!((out.stale_changed, out.planar, out.demand_ratio), (Some(true), PlanarDemand::default(), 0.0));
    }

    #[test]
    fn a_fault_or_a_refusal_reports_the_estimator_and_commands_zero() {
        let e = estimate(TickFlags { gekf_updated: true, fault: true, found: false });
        let out = pack(FRAME, &Decision::FilterFault(e));
        assert_eq!(out.command.flags, CommandFlags::FILTER_RESET);
        assert_eq!(out.telemetry.flags, TelemetryFlags::FILTER_RESET | TelemetryFlags::GEKF_UPDATED);
        assert_estimator_fields(&out.telemetry);
        assert!(out.command.is_zero_speed());
        assert_eq!((out.telemetry.ux_mps, out.planar), (0.0, PlanarDemand::default()));

        let e = estimate(TickFlags { found: true, ..TickFlags::default() });
        let out = pack(FRAME, &Decision::Refused(e));
        assert_eq!(out.command.flags, CommandFlags::FILTER_RESET);
        assert_eq!(out.telemetry.flags, TelemetryFlags::SOURCE_FOUND);
        assert_estimator_fields(&out.telemetry);
        assert_eq!((out.telemetry.ux_mps, out.planar, out.demand_ratio), (0.0, PlanarDemand::default(), 0.0));
    }

    #[test]
    fn a_driven_tick_reports_the_demand_and_the_wheels() {
        let e = estimate(TickFlags::default());
        let out = pack(FRAME, &Decision::Drive(e, Drive::Point));
        assert!(out.command.is_zero_speed(), "the point robot has no wheels");
        assert!(out.command.flags.is_empty() && out.telemetry.flags.is_empty());
        assert_eq!((out.telemetry.ux_mps, out.telemetry.uy_mps), (0.12, -0.04));
        assert_eq!(out.planar, PlanarDemand { ux_mps: 0.12, uy_mps: -0.04 });
        assert_estimator_fields(&out.telemetry);

        let wheels = DriveCommand {
            twist: Twist { linear_mps: 0.2, angular_radps: -1.0 },
            wheels: WheelSpeeds { left_radps: 8.5, right_radps: 3.6 },
            scale: 0.5,
            demand_ratio: 2.0,
            refused: false,
        };
        let out = pack(FRAME, &Decision::Drive(e, Drive::Wheels(wheels)));
        let c = &out.command;
        assert_eq!((c.left_radps, c.right_radps, c.linear_mps, c.angular_radps), (8.5, 3.6, 0.2, -1.0));
        assert_eq!(c.flags, CommandFlags::SATURATED);
        assert_eq!(out.telemetry.flags, TelemetryFlags::SATURATED);
        assert_eq!(out.demand_ratio, 2.0);
        assert_eq!(out.planar, PlanarDemand { ux_mps: 0.12, uy_mps: -0.04 });
        let unsaturated = DriveCommand { scale: 1.0, demand_ratio: 0.9, ..wheels };
        let out = pack(FRAME, &Decision::Drive(e, Drive::Wheels(unsaturated)));
        assert!(out.command.flags.is_empty());
        assert_eq!(out.demand_ratio, 0.9);
    }
}
