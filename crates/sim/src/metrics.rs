//! What a run achieved, as numbers.

use lightseek_control::TickOutput;
use lightseek_core::{Design, EscCounters};
use lightseek_msg::{CommandFlags, WheelCommand};
use serde::Serialize;

use crate::preset::Preset;
use crate::trace::{Trace, TraceRow};

/// Peak values seen over a run, for the summary.
#[derive(Debug, Clone, Copy, Default)]
pub struct Peaks {
    /// Largest planar speed the ESC asked for.
    pub demand_speed_mps: f64,
    /// Largest ratio of a demand to its limit (TB3; > 1 means saturation was needed).
    pub demand_ratio: f64,
    /// Largest commanded forward speed.
    pub linear_mps: f64,
    /// Largest commanded turn rate.
    pub angular_radps: f64,
    /// Largest commanded wheel speed.
    pub wheel_radps: f64,
    /// Ticks whose command had to be scaled down.
    pub saturated_ticks: u64,
    /// Ticks that stopped the robot because the light input was stale or frozen.
    pub stale_ticks: u64,
    /// Ticks run.
    pub ticks: u64,
}

impl Peaks {
    /// Takes one tick's output into account.
    pub fn record(&mut self, out: &TickOutput) {
        let c: &WheelCommand = &out.command;
        self.ticks += 1;
        self.demand_speed_mps = self.demand_speed_mps.max(out.planar.ux_mps.hypot(out.planar.uy_mps));
        self.demand_ratio = self.demand_ratio.max(out.demand_ratio);
        if c.flags.contains(CommandFlags::SATURATED) {
            self.saturated_ticks += 1;
        }
        if c.flags.contains(CommandFlags::STALE_INPUT) {
            self.stale_ticks += 1;
        }
        self.linear_mps = self.linear_mps.max(c.linear_mps.abs());
        self.angular_radps = self.angular_radps.max(c.angular_radps.abs());
        self.wheel_radps = self.wheel_radps.max(c.left_radps.abs()).max(c.right_radps.abs());
    }
}

/// Window at the end of a run over which the residual oscillation is measured.
pub const RESIDUAL_WINDOW_S: f64 = 10.0;

/// The summary written to `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The preset's name.
    pub preset: String,
    /// The design that ran.
    pub design: Design,
    /// Simulated seconds.
    pub duration_s: f64,
    /// The radius `converge_time_s` is measured against.
    pub converge_radius_m: f64,
    /// Time from which the sensor stays within `converge_radius_m` of the source until the
    /// end; `None` if it never settles.
    pub converge_time_s: Option<f64>,
    /// Sensor-to-source distance at the last recorded row.
    pub final_distance_m: f64,
    /// Peak-to-peak of x and y over the last [`RESIDUAL_WINDOW_S`].
    pub residual_ptp_m: [f64; 2],
    /// Largest planar speed the controller demanded.
    pub peak_demand_speed_mps: f64,
    /// Largest demand relative to the robot's limits (TB3 only; > 1: saturated).
    pub peak_demand_ratio: f64,
    /// Largest commanded forward speed (TB3).
    pub peak_linear_mps: f64,
    /// Largest commanded turn rate (TB3).
    pub peak_angular_radps: f64,
    /// Largest commanded wheel speed (TB3).
    pub peak_wheel_radps: f64,
    /// Fraction of ticks whose command was scaled down to the limits.
    pub saturated_fraction: f64,
    /// Ticks that stopped the robot on stale or frozen light input (the daemon's rule).
    pub stale_ticks: u64,
    /// Dither amplitudes at the end.
    pub final_amplitude: [f64; 2],
    /// Filter resets on a fault (GEKF divergence, non-finite state or input).
    pub filter_resets: u64,
    /// Non-finite measurements refused.
    pub rejected_inputs: u64,
    /// Measurements the controller used.
    pub measurements: u64,
}

/// Time from which every row is within `radius` of the source.
pub fn settle_time(rows: &[TraceRow], radius: f64) -> Option<f64> {
    let last_out = rows.iter().rposition(|r| r.distance() >= radius);
    match last_out {
        None => rows.first().map(|r| r.t),
        Some(i) => rows.get(i + 1).map(|r| r.t),
    }
}

/// Peak-to-peak of x and y over rows.
pub fn peak_to_peak(rows: &[TraceRow]) -> [f64; 2] {
    let span = |get: fn(&TraceRow) -> f64| {
        let (lo, hi) =
            rows.iter().map(get).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if hi >= lo { hi - lo } else { 0.0 }
    };
    [span(|r| r.x), span(|r| r.y)]
}

impl Summary {
    /// The numbers of a finished run.
    pub fn compute(
        preset: &Preset,
        trace: &Trace,
        peaks: &Peaks,
        final_amplitude: [f64; 2],
        counters: EscCounters,
    ) -> Summary {
        let end_t = trace.rows.last().map_or(0.0, |r| r.t);
        Summary {
            preset: preset.name.clone(),
            design: preset.controller.esc.design,
            duration_s: preset.duration_s,
            converge_radius_m: preset.converge_radius_m,
            converge_time_s: settle_time(&trace.rows, preset.converge_radius_m),
            final_distance_m: trace.rows.last().map_or(f64::NAN, TraceRow::distance),
            residual_ptp_m: peak_to_peak(trace.since(end_t - RESIDUAL_WINDOW_S)),
            peak_demand_speed_mps: peaks.demand_speed_mps,
            peak_demand_ratio: peaks.demand_ratio,
            peak_linear_mps: peaks.linear_mps,
            peak_angular_radps: peaks.angular_radps,
            peak_wheel_radps: peaks.wheel_radps,
            saturated_fraction: if peaks.ticks == 0 { 0.0 } else { peaks.saturated_ticks as f64 / peaks.ticks as f64 },
            stale_ticks: peaks.stale_ticks,
            final_amplitude,
            filter_resets: counters.filter_resets,
            rejected_inputs: counters.rejected_inputs,
            measurements: counters.measurements,
        }
    }

    /// A few lines for a person.
    pub fn human(&self) -> String {
        let conv = match self.converge_time_s {
            Some(t) => format!("within {:.2} m from t = {t:.1} s", self.converge_radius_m),
            None => format!("never settled within {:.2} m", self.converge_radius_m),
        };
        format!(
            "{preset} / {design}: {conv}; final distance {d:.3} m; residual p-p over the last {w} s \
             x {px:.4} m, y {py:.4} m; a = ({ax:.4}, {ay:.4}); peak demand {sp:.3} m/s{sat}",
            preset = self.preset,
            design = self.design,
            d = self.final_distance_m,
            w = RESIDUAL_WINDOW_S,
            px = self.residual_ptp_m[0],
            py = self.residual_ptp_m[1],
            ax = self.final_amplitude[0],
            ay = self.final_amplitude[1],
            sp = self.peak_demand_speed_mps,
            sat = if self.peak_demand_ratio > 0.0 {
                format!(
                    " ({:.0} % of the robot's limits, saturated {:.1} % of ticks)",
                    100.0 * self.peak_demand_ratio,
                    100.0 * self.saturated_fraction
                )
            } else {
                String::new()
            },
        )
    }
}
