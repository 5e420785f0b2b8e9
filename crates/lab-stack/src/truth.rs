//! Reads tb3-sim's ground-truth CSV and judges a run from it. The row type is tb3-sim's
//! [`TruthRow`], the one the simulator writes with.

use std::path::Path;

use lightseek_sim::TraceRow;
use lightseek_sim::metrics::{peak_to_peak, settle_time};
pub use lightseek_tb3_sim::truth::{COLUMNS, CsvError, TruthRow};
use serde::Serialize;

/// The newest telemetry at or before `t_ns`, walking `i` forward (rows and telemetry both in
/// time order): how ground-truth or odometry rows meet the tick of their time.
pub fn telemetry_at<'a>(
    telemetry: &'a [lightseek_bus::EscTelemetry],
    i: &mut usize,
    t_ns: u64,
) -> Option<&'a lightseek_bus::EscTelemetry> {
    while *i + 1 < telemetry.len() && telemetry[*i + 1].t_ns <= t_ns {
        *i += 1;
    }
    telemetry.get(*i).filter(|t| t.t_ns <= t_ns)
}

/// Copies the controller's state of a tick (amplitudes, gradient estimate, J, measured
/// objective) into a trace row for the figures.
pub fn with_estimator(row: &mut TraceRow, t: &lightseek_bus::EscTelemetry) {
    row.a_x = t.a_x;
    row.a_y = t.a_y;
    row.grad_x = t.grad_x;
    row.grad_y = t.grad_y;
    row.j_x = t.j_x;
    row.j_y = t.j_y;
    row.f_meas = t.f;
}

/// Reads and parses the CSV at `path`; a half-written last row is skipped.
pub fn read(path: &Path) -> Result<Vec<TruthRow>, CsvError> {
    lightseek_tb3_sim::truth::read(path)
}

/// Parses CSV text (header first); `origin` names the text in errors.
pub fn parse(text: &str, origin: &str) -> std::io::Result<Vec<TruthRow>> {
    lightseek_tb3_sim::truth::parse(text).map_err(|e| std::io::Error::new(e.kind(), format!("{origin}: {e}")))
}

/// As a simulator trace row, so the offline metrics and plots apply.
pub fn to_trace_row(r: &TruthRow) -> TraceRow {
    TraceRow {
        t: r.t,
        x: r.x,
        y: r.y,
        f: r.light,
        src_x: r.src_x,
        src_y: r.src_y,
        theta: r.theta,
        light: r.light,
        v: r.cmd_v,
        omega: r.cmd_w,
        ..TraceRow::default()
    }
}

/// What a loopback run achieved.
#[derive(Debug, Clone, Serialize)]
pub struct RunJudgement {
    /// Length of the recorded run [s].
    pub duration_s: f64,
    /// Ground-truth rows recorded.
    pub rows: usize,
    /// The settling radius the run is judged with.
    pub converge_radius_m: f64,
    /// From when the sensor stayed within the radius until the end.
    pub converge_time_s: Option<f64>,
    /// Sensor to source at the end.
    pub final_distance_m: f64,
    /// Closest the sensor came to the source.
    pub min_distance_m: f64,
    /// Peak-to-peak x and y of the last 10 s: the oscillation left at the source.
    pub residual_ptp_m: [f64; 2],
}

/// Judges a run by the offline simulator's metrics, settling within `radius_m`.
pub fn judge(rows: &[TruthRow], radius_m: f64) -> RunJudgement {
    let trace: Vec<TraceRow> = rows.iter().map(to_trace_row).collect();
    let end_t = rows.last().map_or(0.0, |r| r.t);
    let tail_start = trace.partition_point(|r| r.t < end_t - 10.0);
    RunJudgement {
        duration_s: end_t,
        rows: rows.len(),
        converge_radius_m: radius_m,
        converge_time_s: settle_time(&trace, radius_m),
        final_distance_m: rows.last().map_or(f64::NAN, TruthRow::distance),
        min_distance_m: rows.iter().map(TruthRow::distance).fold(f64::INFINITY, f64::min),
        residual_ptp_m: peak_to_peak(&trace[tail_start..]),
    }
}

/// The motor device was commanded to stand still in this row.
pub fn is_stopped(r: &TruthRow) -> bool {
    r.is_stopped()
}

/// Time from `t_ns` to the first row from which the command is zero until `until_ns`
/// (CLOCK_MONOTONIC), in ms; `None` if it never stopped for good in that window.
pub fn stop_latency_ms(rows: &[TruthRow], t_ns: u64, until_ns: u64) -> Option<f64> {
    let window: Vec<&TruthRow> = rows.iter().filter(|r| r.mono_ns >= t_ns && r.mono_ns < until_ns).collect();
    let first_stopped = match window.iter().rposition(|r| !is_stopped(r)) {
        None => window.first(),
        Some(i) => window.get(i + 1),
    }?;
    Some((first_stopped.mono_ns - t_ns) as f64 * 1e-6)
}

/// Time from `t_ns` to the first row that moves again, in ms.
pub fn resume_latency_ms(rows: &[TruthRow], t_ns: u64) -> Option<f64> {
    rows.iter().find(|r| r.mono_ns >= t_ns && !is_stopped(r)).map(|r| (r.mono_ns - t_ns) as f64 * 1e-6)
}
