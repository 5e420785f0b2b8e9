//! The homing design's numbers over the evaluation matrix (issue 12 item 6): settled fraction
//! and times, when it reports found and how still it stands then, the gradient estimate's
//! direction error, and the largest command against the limits.
//!
//! `cargo run --release -p lightseek-sim --example homing_eval -- <preset> <set> [design]`
//! with `<set>` one of `target` (2 m, lamp 0.5 m, 1 % + 5 lx, 50 ms, 5 headings x 3 seeds),
//! `quick` (the matrix's quick subset), `near` (1 and 2 m of the full matrix), `full`.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a benchmark: a panic is the failure report

use lightseek_core::Design;
use lightseek_msg::TelemetryFlags;
use lightseek_sim::matrix::{Axes, RunSpec};
use lightseek_sim::{Preset, RunOptions, run_with};
use lightseek_tb3::DriveLimits;
use rayon::prelude::*;

#[derive(Debug, Clone, Copy)]
struct Outcome {
    spec: RunSpec,
    settle_s: Option<f64>,
    found_s: Option<f64>,
    /// Largest distance to the lamp while reporting found.
    found_max_dist_m: f64,
    /// Largest motion of the sensor point while reporting found (from where it stopped).
    found_drift_m: f64,
    final_dist_m: f64,
    dir_err_median_deg: f64,
    /// Largest commanded value over its limit (linear, angular, wheel).
    peak_command_ratio: f64,
    stale_ticks: u64,
    /// Moving lamp: seconds from the jump (`JUMP_S`) to found again, after a resume.
    refound_s: Option<f64>,
    /// Found before the jump.
    found_before_jump: bool,
}

/// When `tb3-moving`'s lamp jumps.
const JUMP_S: f64 = 45.0;

fn run_spec(base: &Preset, spec: &RunSpec, horizon_s: f64, design: Option<Design>) -> Outcome {
    let mut preset = spec.apply(base, horizon_s).unwrap();
    if let Some(d) = design {
        preset.controller.esc.design = d;
    }
    let limits = DriveLimits::TB3_BURGER;
    let mut ticks = Vec::new();
    let r = run_with(&preset, &RunOptions { record_every: 1, ..RunOptions::default() }, |t| {
        ticks.push((t.output.telemetry.flags, t.output.command));
    })
    .unwrap();
    let rows = &r.trace.rows;
    let radius = preset.converge_radius_m;
    let mut found_s = None;
    let mut found_at: Option<[f64; 2]> = None;
    let (mut found_max_dist_m, mut found_drift_m) = (0.0_f64, 0.0_f64);
    let mut angles = Vec::new();
    let mut peak = 0.0_f64;
    let (mut resumed, mut refound_s, mut found_before_jump) = (false, None, false);
    for (row, (flags, cmd)) in rows.iter().zip(&ticks) {
        peak = peak
            .max(cmd.linear_mps.abs() / limits.max_linear_mps)
            .max(cmd.angular_radps.abs() / limits.max_angular_radps)
            .max(cmd.left_radps.abs().max(cmd.right_radps.abs()) / limits.max_wheel_radps);
        let is_found = flags.contains(TelemetryFlags::SOURCE_FOUND);
        found_before_jump |= is_found && row.t < JUMP_S;
        if row.t > JUMP_S {
            resumed |= !is_found;
            if resumed && is_found && refound_s.is_none() {
                refound_s = Some(row.t - JUMP_S);
            }
        }
        if is_found {
            found_s.get_or_insert(row.t);
            let at = *found_at.get_or_insert([row.x, row.y]);
            found_max_dist_m = found_max_dist_m.max(row.distance());
            found_drift_m = found_drift_m.max((row.x - at[0]).hypot(row.y - at[1]));
        } else {
            found_at = None;
        }
        if row.distance() >= radius
            && let Some(e) = lightseek_sim::matrix::direction_error_deg(row, spec.heading_rad)
        {
            angles.push(e);
        }
    }
    angles.sort_by(f64::total_cmp);
    Outcome {
        spec: *spec,
        settle_s: r.summary.converge_time_s,
        found_s,
        found_max_dist_m,
        found_drift_m,
        final_dist_m: r.summary.final_distance_m,
        dir_err_median_deg: angles.get(angles.len() / 2).copied().unwrap_or(f64::NAN),
        peak_command_ratio: peak,
        stale_ticks: r.summary.stale_ticks,
        refound_s,
        found_before_jump,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let base = Preset::load(args.get(1).map_or("tb3", String::as_str)).unwrap();
    let set = args.get(2).map_or("target", String::as_str);
    let design = args.get(3).filter(|d| !d.is_empty() && *d != "-").map(|d| d.parse::<Design>().unwrap());
    let mut axes = Axes::full();
    if set == "trace" {
        // One run, one line per second: where it is and what the controller thinks.
        let spec = axes.specs()[args.get(4).map_or(0, |i| i.parse().unwrap())];
        let mut preset = spec.apply(&base, axes.horizon_s).unwrap();
        if let Some(d) = design {
            preset.controller.esc.design = d;
        }
        println!("{spec:?}");
        let mut k = 0_u64;
        let r = run_with(&preset, &RunOptions { record_every: 1, ..RunOptions::default() }, |t| {
            k += 1;
            if k.is_multiple_of(50) {
                let m = &t.output.telemetry;
                println!(
                    "t {:5.1} a ({:.4},{:.4}) g ({:+.3},{:+.3}) j ({:.4},{:.4}) u ({:+.3},{:+.3}) found {}",
                    t.now_ns as f64 * 1e-9,
                    m.a_x,
                    m.a_y,
                    m.grad_x,
                    m.grad_y,
                    m.j_x,
                    m.j_y,
                    m.ux_mps,
                    m.uy_mps,
                    m.flags.contains(TelemetryFlags::SOURCE_FOUND)
                );
            }
        })
        .unwrap();
        for row in r.trace.rows.iter().step_by(100) {
            println!(
                "t {:5.1} dist {:.3} true g ({:+.3},{:+.3})",
                row.t,
                row.distance(),
                row.true_grad_x,
                row.true_grad_y
            );
        }
        return;
    }
    match set {
        "target" => {
            axes.distances_m = vec![2.0];
            axes.heights_m = vec![0.5];
            axes.corners = vec![[0.01, 5.0, 0.05]];
        }
        "quick" => axes = Axes::quick(),
        "near" => axes.distances_m = vec![1.0, 2.0],
        "far" => axes.distances_m = vec![3.0],
        "full" => {}
        "moving" => {
            axes.distances_m = vec![2.0];
            axes.heights_m = vec![0.5];
            axes.corners = vec![[0.01, 0.0, 0.05]];
        }
        other => panic!("unknown set {other}"),
    }
    // Robustness beyond the matrix: other noise seeds and headings (`SEEDS=7,8,9 HEADINGS=7`).
    if let Ok(v) = std::env::var("SEEDS") {
        axes.seeds = v.split(',').map(|x| x.parse().unwrap()).collect();
    }
    if let Ok(v) = std::env::var("HEADINGS") {
        axes.set_headings(v.parse().unwrap());
    }
    let specs = axes.specs();
    let t0 = std::time::Instant::now();
    let out: Vec<Outcome> = specs.par_iter().map(|s| run_spec(&base, s, axes.horizon_s, design)).collect();
    let n = out.len();
    let settled: Vec<f64> = out.iter().filter_map(|o| o.settle_s).collect();
    let found: Vec<&Outcome> = out.iter().filter(|o| o.found_s.is_some()).collect();
    let mut times = settled.clone();
    times.sort_by(f64::total_cmp);
    let mut dirs: Vec<f64> = out.iter().map(|o| o.dir_err_median_deg).filter(|d| d.is_finite()).collect();
    dirs.sort_by(f64::total_cmp);
    println!(
        "{} {set} ({n} runs, {:.0} s): settled {}/{n} ({:.1} %), worst {:.1} s, median {:.1} s; found {}/{n}, \
         worst found {:.1} s, max dist while found {:.3} m, max drift while found {:.3} m; worst final {:.3} m; \
         direction error median of run medians {:.1} deg, worst run {:.1} deg; peak command / limit {:.3}; stale ticks {}",
        base.name,
        t0.elapsed().as_secs_f64(),
        settled.len(),
        100.0 * settled.len() as f64 / n as f64,
        times.last().copied().unwrap_or(f64::NAN),
        times.get(times.len() / 2).copied().unwrap_or(f64::NAN),
        found.len(),
        found.iter().filter_map(|o| o.found_s).fold(0.0, f64::max),
        found.iter().map(|o| o.found_max_dist_m).fold(0.0, f64::max),
        found.iter().map(|o| o.found_drift_m).fold(0.0, f64::max),
        out.iter().map(|o| o.final_dist_m).fold(0.0, f64::max),
        dirs.get(dirs.len() / 2).copied().unwrap_or(f64::NAN),
        dirs.last().copied().unwrap_or(f64::NAN),
        out.iter().map(|o| o.peak_command_ratio).fold(0.0, f64::max),
        out.iter().map(|o| o.stale_ticks).sum::<u64>(),
    );
    if set == "moving" {
        let re: Vec<Option<f64>> = out.iter().map(|o| o.refound_s).collect();
        println!(
            "  moving: found before the jump {}/{n}; found again after it {}/{n}, worst {:.1} s after the jump; {re:?}",
            out.iter().filter(|o| o.found_before_jump).count(),
            re.iter().flatten().count(),
            re.iter().flatten().copied().fold(0.0, f64::max)
        );
    }
    let mut worst: Vec<&Outcome> = out.iter().collect();
    worst.sort_by(|a, b| b.settle_s.unwrap_or(1e9).total_cmp(&a.settle_s.unwrap_or(1e9)));
    for o in worst.iter().take(8) {
        let s = &o.spec;
        println!(
            "  d {} h {:.2} lamp {} noise {}+{} lag {} seed {} {:?}: settle {:?} found {:?} final {:.3} found-dist {:.3} dir {:.0}",
            s.distance_m,
            s.heading_rad,
            s.height_m,
            s.noise_rel,
            s.noise_abs_lx,
            s.lag_s,
            s.seed,
            s.motor,
            o.settle_s.map(|t| (t * 10.0).round() / 10.0),
            o.found_s.map(|t| (t * 10.0).round() / 10.0),
            o.final_dist_m,
            o.found_max_dist_m,
            o.dir_err_median_deg
        );
    }
}
