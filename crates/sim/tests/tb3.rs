//! The shipped `tb3` preset (the homing design) on the TB3 plant, judged like issue 12's
//! target: from 2 m (lamp 0.5 m, 1 % + 5 lx noise, 50 ms lag) over 5 headings x 3 seeds, both
//! motor paths. Measured (release, 2026-12-18): worst settle 18.2 s, found in 15/15 by 36 s,
//! standing at most 0.031 m from the lamp once found, direction error of the estimate ~7 deg
//! median. The asserts keep margins for other machines' rounding, not for a slower design.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::Design;
use lightseek_msg::TelemetryFlags;
use lightseek_sim::matrix::{Axes, RunSpec, direction_error_deg};
use lightseek_sim::{Preset, RunOptions, run_with};
use lightseek_tb3::DriveLimits;

/// Bounds of the direction-error test (set from measurements with margin, see the test).
const DIR_MEDIAN_BOUND_DEG: f64 = 20.0;
const DIR_MOST_BOUND_DEG: f64 = 30.0;

struct Judged {
    settle_s: Option<f64>,
    found_s: Option<f64>,
    /// Largest distance to the lamp while reporting found.
    found_dist_m: f64,
    /// Largest commanded value over its limit.
    command_ratio: f64,
    /// Median direction error of the estimate outside the settle radius.
    dir_err_deg: f64,
}

fn target_specs() -> Vec<RunSpec> {
    let mut axes = Axes::full();
    axes.distances_m = vec![2.0];
    axes.heights_m = vec![0.5];
    axes.corners = vec![[0.01, 5.0, 0.05]];
    axes.specs()
}

fn judge(preset: &Preset, spec: &RunSpec, design: Option<Design>) -> Judged {
    let mut p = spec.apply(preset, 60.0).unwrap();
    if let Some(d) = design {
        p.controller.esc.design = d;
    }
    let mut ticks = Vec::new();
    let r = run_with(&p, &RunOptions { record_every: 1, ..RunOptions::default() }, |t| {
        ticks.push((t.output.telemetry.flags, t.output.command));
    })
    .unwrap();
    let lim = DriveLimits::TB3_BURGER;
    let (mut found_s, mut found_dist_m, mut command_ratio) = (None, 0.0_f64, 0.0_f64);
    let mut angles = Vec::new();
    for (row, (flags, c)) in r.trace.rows.iter().zip(&ticks) {
        command_ratio = command_ratio
            .max(c.linear_mps.abs() / lim.max_linear_mps)
            .max(c.angular_radps.abs() / lim.max_angular_radps)
            .max(c.left_radps.abs().max(c.right_radps.abs()) / lim.max_wheel_radps);
        if flags.contains(TelemetryFlags::SOURCE_FOUND) {
            found_s.get_or_insert(row.t);
            found_dist_m = found_dist_m.max(row.distance());
        }
        if row.distance() >= p.converge_radius_m
            && let Some(e) = direction_error_deg(row, spec.heading_rad)
        {
            angles.push(e);
        }
    }
    angles.sort_by(f64::total_cmp);
    Judged {
        settle_s: r.summary.converge_time_s,
        found_s,
        found_dist_m,
        command_ratio,
        dir_err_deg: angles.get(angles.len() / 2).copied().unwrap_or(f64::NAN),
    }
}

#[test]
fn tb3_homing_from_2m_settles_within_25s_finds_and_stands_within_5cm() {
    let p = Preset::load("tb3").unwrap();
    assert_eq!(p.controller.esc.design, Design::Homing);
    let specs = target_specs();
    assert_eq!(specs.len(), 15);
    let (mut settles, mut found_worst, mut found_dist) = (Vec::new(), 0.0_f64, 0.0_f64);
    for spec in &specs {
        let j = judge(&p, spec, None);
        let settle = j.settle_s.unwrap_or(f64::INFINITY);
        settles.push(settle);
        found_worst = found_worst.max(j.found_s.unwrap_or(f64::INFINITY));
        found_dist = found_dist.max(j.found_dist_m);
        assert!(settle <= 25.0, "{spec:?}: settled at {settle:.1} s");
        let found = j.found_s.unwrap_or(f64::INFINITY);
        assert!(found <= 50.0, "{spec:?}: found at {found:.1} s");
        assert!(j.found_dist_m <= 0.05, "{spec:?}: {:.3} m from the lamp while found", j.found_dist_m);
        assert!(j.command_ratio <= 1.0 + 1e-9, "{spec:?}: command {:.3} x the limits", j.command_ratio);
        // The estimate points at the lamp: measured 4-12 deg per run.
        assert!(j.dir_err_deg < 25.0, "{spec:?}: direction error {:.1} deg", j.dir_err_deg);
    }
    // The figures presets/tb3.toml and docs/tuning-tb3.md ("Issue 25") quote: median 14.3 s,
    // worst 15.2 s, found by 38.9 s, within 0.029 m while found.
    settles.sort_by(f64::total_cmp);
    let (median, worst) = (settles[settles.len() / 2], settles[settles.len() - 1]);
    assert!((median - 14.3).abs() < 0.051 && (worst - 15.2).abs() < 0.051, "median {median:.2} s, worst {worst:.2} s");
    assert!((found_worst - 38.9).abs() < 0.051, "found by {found_worst:.2} s");
    assert!((found_dist - 0.029).abs() < 0.0006, "{found_dist:.4} m while found");
}

#[test]
fn the_seed_design_on_the_same_preset_is_far_slower() {
    // The homing design's reason to exist: the seed's GEKF design moves only through the
    // dither's Lie-bracket average. Two headings are enough to show it.
    let p = Preset::load("tb3").unwrap();
    for spec in target_specs().iter().take(2) {
        let homing = judge(&p, spec, None).settle_s.unwrap();
        let gekf = judge(&p, spec, Some(Design::Gekf)).settle_s.unwrap_or(f64::INFINITY);
        assert!(gekf > 1.5 * homing, "{spec:?}: gekf {gekf:.1} s vs homing {homing:.1} s");
    }
}

#[test]
fn the_estimate_points_at_the_lamp_over_a_sub_matrix() {
    // Issue 12 item 3: the gradient estimate's direction error against the true gradient,
    // outside the settle radius, over starts 1/2/3 m x 2 headings, lamp 0.5 m, 2 % + 5 lx,
    // 100 ms lag, on a seed the matrix does not use, 40 s. Measured (release, seeds 1-10, the
    // same sub-matrix): median of the six run medians 5.0-12.9 deg; at least 5 of 6 runs below
    // 25 deg on every seed, the odd run up to 65 deg (a start facing away, the estimate
    // turning). The bounds keep margin for other seeds and machines.
    use lightseek_sim::matrix::{Entry, run_matrix};
    let p = Preset::load("tb3").unwrap();
    let mut axes = Axes::full();
    axes.set_headings(2);
    axes.heights_m = vec![0.5];
    axes.corners = vec![[0.02, 5.0, 0.10]];
    axes.seeds = vec![7];
    axes.horizon_s = 40.0;
    let m = run_matrix(&lightseek_sim::BareTick, &[Entry::new(&p, None, false)], &axes, Some(2)).unwrap();
    let mut medians: Vec<f64> = m.runs.iter().filter_map(|r| r.dir_err_median_deg).collect();
    assert_eq!(medians.len(), 6, "every run has rows outside the radius");
    medians.sort_by(f64::total_cmp);
    let median = medians[medians.len() / 2];
    assert!(median < DIR_MEDIAN_BOUND_DEG, "median direction error {median:.1} deg ({medians:?})");
    let most = medians.iter().filter(|&&d| d < DIR_MOST_BOUND_DEG).count();
    assert!(most >= 5, "only {most} of 6 runs point within {DIR_MOST_BOUND_DEG} deg ({medians:?})");
}

/// A sensor three times noisier than the filter's model (3 % against 1 %) under the matrix's
/// tallest lamp: before the filter measured its own noise, two of these runs reported found
/// 0.10 m from the lamp on a gradient estimate 10x low (docs/tuning-tb3.md, "The finish,
/// made honest"). Now a found flag means the lamp is near, and every run settles.
#[test]
fn a_sensor_noisier_than_the_model_never_reports_found_away_from_the_lamp() {
    let p = Preset::load("tb3").unwrap();
    let mut axes = Axes::full();
    axes.distances_m = vec![2.0];
    axes.heights_m = vec![0.8];
    axes.corners = vec![[0.03, 5.0, 0.05], [0.03, 5.0, 0.1]];
    let specs = axes.specs();
    assert_eq!(specs.len(), 30);
    let (mut found, mut farthest_m) = (0, 0.0_f64);
    for spec in &specs {
        let j = judge(&p, spec, None);
        assert!(j.settle_s.is_some(), "{spec:?}: never settled");
        if j.found_s.is_some() {
            found += 1;
            farthest_m = farthest_m.max(j.found_dist_m);
        }
        assert!(j.found_dist_m <= 0.08, "{spec:?}: found {:.3} m from the lamp", j.found_dist_m);
    }
    eprintln!("found in {found} of 30 runs, at most {farthest_m:.3} m from the lamp");
}
