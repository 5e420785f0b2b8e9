//! Issue 25's figures on any slice of the extended matrix, on the bare tick, for the tuning
//! loop (the whole stack: `lightseek-lab matrix`): settled, still once found, found, the
//! farthest while found and the target's median, overall and per noise multiple.
//!
//! `cargo run --release -p lightseek-sim --example issue25_eval -- <preset> [KEY=v1,v2 ...]`
//! with keys `dist`, `height`, `amb`, `rel`, `abs`, `lag` (levels), `headings` (a count),
//! `heading_offset_deg` (turns every heading), `seeds` (`first..last`), `threads`, `json`
//! (a file for the runs). Default: the extended matrix, 2 threads.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a tool: a panic is the failure report

use std::collections::BTreeMap;

use lightseek_sim::matrix::{Aggregate, Axes, Entry, RunOutcome, run_matrix};
use lightseek_sim::{BareTick, Preset};

fn levels(v: &str) -> Vec<f64> {
    v.split(',').map(|x| x.parse().unwrap()).collect()
}

fn line(name: &str, a: &Aggregate) -> String {
    let opt = |v: Option<f64>| v.map_or_else(|| ">120".to_owned(), |t| format!("{t:.1}"));
    format!(
        "{name:<22} settled {}/{} ({:.2} %)  median {}  worst {}  found {}  still {}/{} ({:.1} %)  farthest-found {}  released {}",
        a.settled,
        a.runs,
        100.0 * a.settled_fraction,
        opt(a.median_settle_s),
        opt(a.worst_settle_s),
        a.found_at_end,
        a.settled_found_still,
        a.settled,
        100.0 * a.settled_found_still as f64 / a.settled.max(1) as f64,
        a.found_max_distance_m.map_or_else(|| "-".to_owned(), |d| format!("{d:.3}")),
        a.runs_with_release,
    )
}

/// One run, a line per half second: where it is against what the controller thinks (the
/// estimate turned into the world's frame by the true start heading).
fn print_trace(base: &Preset, axes: &Axes, index: usize) {
    let spec = axes.specs()[index];
    let preset = spec.apply(base, axes.horizon_s).unwrap();
    println!("{spec:?}");
    let mut lines = Vec::new();
    let r =
        lightseek_sim::run_with(&preset, &lightseek_sim::RunOptions { record_every: 1, ..Default::default() }, |t| {
            let m = &t.output.telemetry;
            lines.push((m.a_x, m.a_y, m.flags.contains(lightseek_msg::TelemetryFlags::SOURCE_FOUND)));
        })
        .unwrap();
    let (s, c) = spec.heading_rad.sin_cos();
    for (row, (ax, ay, found)) in r.trace.rows.iter().zip(&lines).step_by(50) {
        let (ex, ey) = (c * row.grad_x - s * row.grad_y, s * row.grad_x + c * row.grad_y);
        println!(
            "t {:6.2} pos ({:+.3},{:+.3}) dist {:.3} g ({:+.3},{:+.3}) true ({:+.3},{:+.3}) a ({:.3},{:.3}) u ({:+.3},{:+.3}) {}",
            row.t,
            row.x,
            row.y,
            row.distance(),
            ex,
            ey,
            row.true_grad_x,
            row.true_grad_y,
            ax,
            ay,
            row.ux,
            row.uy,
            if *found { "FOUND" } else { "" }
        );
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset = Preset::load(args.first().map_or("tb3", String::as_str)).unwrap();
    let mut axes = Axes::extended();
    let mut threads = 2;
    let mut json = None;
    let mut offset_deg = 0.0_f64;
    let mut trace = None;
    for kv in args.iter().skip(1) {
        let (k, v) = kv.split_once('=').unwrap();
        match k {
            "dist" => axes.distances_m = levels(v),
            "height" => axes.heights_m = levels(v),
            "amb" => axes.ambient_fractions = levels(v),
            "rel" => axes.noise_rel = levels(v),
            "abs" => axes.noise_abs_lx = levels(v),
            "lag" => axes.lags_s = levels(v),
            "headings" => axes.set_headings(v.parse().unwrap()),
            "heading_offset_deg" => offset_deg = v.parse().unwrap(),
            "seeds" => {
                let (a, b) = v.split_once("..").unwrap();
                axes.seeds = (a.parse().unwrap()..=b.parse().unwrap()).collect();
            }
            "threads" => threads = v.parse().unwrap(),
            "json" => json = Some(v.to_owned()),
            "trace" => trace = Some(v.parse::<usize>().unwrap()),
            _ => panic!("unknown key {k}"),
        }
    }
    for h in &mut axes.headings_rad {
        *h += offset_deg.to_radians();
    }
    eprintln!("{}", axes.describe());
    if let Some(i) = trace {
        print_trace(&preset, &axes, i);
        return;
    }
    let t0 = std::time::Instant::now();
    let r = run_matrix(&BareTick, &[Entry::new(&preset, None, false)], &axes, Some(threads)).unwrap();
    eprintln!("{:.1} s", t0.elapsed().as_secs_f64());
    let d = &r.designs[0];
    println!("{}", line("all", &d.overall));
    for c in &d.conditions {
        if matches!(c.axis, "noise_x" | "target" | "target_2x" | "distance_m" | "height_m" | "ambient") {
            println!("{}", line(&format!("{}={}", c.axis, c.level), &c.agg));
        }
    }
    // Why settled runs are not still: never found, or found beyond the radius.
    let settled: Vec<&RunOutcome> = r.runs.iter().filter(|o| o.settle_s.is_some()).collect();
    let mut why: BTreeMap<String, usize> = BTreeMap::new();
    for o in &settled {
        let k = match o.found_first_end_max_distance_m {
            None if o.found_s.is_none() => "never found".to_owned(),
            None => "found, released at the end".to_owned(),
            Some(d) if d > 0.05 => format!("found beyond 0.05 m (lamp {} m)", o.spec.height_m),
            Some(_) => continue,
        };
        *why.entry(k).or_default() += 1;
    }
    for (k, n) in why {
        println!("  not still: {k}: {n}");
    }
    if let Some(path) = json {
        std::fs::write(path, serde_json::to_string(&r.runs).unwrap()).unwrap();
    }
}
