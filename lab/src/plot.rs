//! `lightseek-lab plot FILE.mcap`: the figures `lightseek-lab simulate` draws (x, y, f, a, |J|, the
//! path), from a recorded run. With the simulator's ground truth the path is the true one;
//! without (the robot) it is the odometry path from the recorded wheel states, and the lamp
//! marker is where the light was brightest.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use lightseek_bus::{EscTelemetry, WheelState};
use lightseek_lab_stack::truth::{telemetry_at, with_estimator};
use lightseek_record::Recording;
use lightseek_record::derive::OdomTrack;
use lightseek_sim::plot::{self, Series};
use lightseek_sim::{Trace, TraceRow};
use lightseek_tb3::SENSOR_OFFSET_M;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The recording.
    file: PathBuf,
    /// Output directory for the figures; default `<file stem>-plots/` beside it.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn with_telemetry(row: &mut TraceRow, t: &EscTelemetry) {
    with_estimator(row, t);
    row.ux = t.ux_mps;
    row.uy = t.uy_mps;
}

/// Trace rows from the ground truth (one per truth record) with the telemetry of the time.
fn from_truth(rec: &Recording) -> Vec<TraceRow> {
    let t0 = rec.ground_truth.first().map_or(0, |g| g.t_ns);
    let mut i = 0;
    rec.ground_truth
        .iter()
        .map(|g| {
            let mut row = TraceRow {
                t: g.t_ns.saturating_sub(t0) as f64 * 1e-9,
                x: g.x_m,
                y: g.y_m,
                f: g.light,
                src_x: g.src_x_m,
                src_y: g.src_y_m,
                theta: g.theta_rad,
                light: g.light,
                v: g.cmd_v_mps,
                omega: g.cmd_w_radps,
                ..TraceRow::default()
            };
            if let Some(t) = telemetry_at(&rec.telemetry, &mut i, g.t_ns) {
                with_telemetry(&mut row, t);
            }
            row
        })
        .collect()
}

/// Trace rows from the telemetry with the odometry sensor point (no ground truth).
fn from_odometry(rec: &Recording) -> Vec<TraceRow> {
    let t0 = rec.telemetry.first().map_or(0, |t| t.t_ns);
    let mut odom = OdomTrack::default();
    let mut w = 0;
    let wheels: &[WheelState] = &rec.wheel_state;
    let mut rows: Vec<TraceRow> = rec
        .telemetry
        .iter()
        .map(|t| {
            while w < wheels.len() && wheels[w].t_ns <= t.t_ns {
                odom.update(&wheels[w]);
                w += 1;
            }
            let p = odom.pose();
            let (x, y) = (p.x_m + SENSOR_OFFSET_M * p.theta_rad.cos(), p.y_m + SENSOR_OFFSET_M * p.theta_rad.sin());
            let mut row = TraceRow {
                t: t.t_ns.saturating_sub(t0) as f64 * 1e-9,
                x,
                y,
                f: t.f,
                theta: p.theta_rad,
                ..TraceRow::default()
            };
            with_telemetry(&mut row, t);
            row
        })
        .collect();
    // The lamp marker: where the measured objective was highest.
    if let Some(best) = rows.iter().filter(|r| r.f.is_finite()).max_by(|a, b| a.f.total_cmp(&b.f)).copied() {
        for r in &mut rows {
            (r.src_x, r.src_y) = (best.x, best.y);
        }
    }
    rows
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let rec = lightseek_record::open(&args.file)?;
    if let Some(t) = &rec.truncated {
        eprintln!("note: {}: {t}", args.file.display());
    }
    if rec.telemetry.is_empty() {
        bail!("{}: no telemetry recorded: nothing to plot", args.file.display());
    }
    let truth = !rec.ground_truth.is_empty();
    if !truth && rec.wheel_state.is_empty() {
        bail!("{}: neither ground truth nor wheel states recorded: no path to plot", args.file.display());
    }
    let rows = if truth { from_truth(&rec) } else { from_odometry(&rec) };
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args.file.file_stem().map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
        args.file.with_file_name(format!("{stem}-plots"))
    });
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let label = if truth { "recorded (ground truth)" } else { "recorded (odometry)" };
    let trace = Trace { rows };
    let files = plot::write_all(&out, &[Series { label: label.into(), trace: &trace }], 1.1)?;
    println!(
        "{} figures from {} ({} path{}) in {}",
        files.len(),
        args.file.display(),
        if truth { "true" } else { "odometry" },
        if truth { "" } else { "; lamp marker: where the light was brightest" },
        out.display()
    );
    Ok(())
}
