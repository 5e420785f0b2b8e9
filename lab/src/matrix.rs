//! `lightseek-lab matrix`: every design over the evaluation matrix (issue 12), in parallel; a
//! table per design and per condition, `matrix.json` with every run, and the figure.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use lightseek_core::Design;
use lightseek_sim::Preset;
use lightseek_sim::matrix::{Aggregate, Axes, Entry, MatrixResult, MotorRule, run_matrix};
use lightseek_tb3::MotorKind;

use crate::stack_choice::StackArgs;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Presets to judge (names or TOML paths); each runs its own controller.
    #[arg(long, value_delimiter = ',', default_value = "tb3")]
    preset: Vec<String>,
    /// Designs to run on each preset; default: each preset's own.
    #[arg(long, value_delimiter = ',')]
    design: Vec<Design>,
    /// The tuning loop's subset: distance x heading x height at two corners (1 %, 5 lx, 50 ms)
    /// and (3 %, 10 lx, 150 ms), seed 1 (90 runs per design instead of 3645).
    #[arg(long)]
    quick: bool,
    /// Issue 25's extended matrix: the full one with a 15 lx floor (3x the `tb3` filter's
    /// 5 lx) and a bright room (ambient 20 % of the peak) beside 5 %: 9720 runs per design.
    #[arg(long, conflicts_with = "quick")]
    extended: bool,
    /// Ambient levels, fractions of the peak under the lamp (0.05 = 5 %; replaces the axis).
    #[arg(long, value_delimiter = ',')]
    ambient: Vec<f64>,
    /// Start distances [m] (replaces the axis).
    #[arg(long, value_delimiter = ',')]
    distances: Vec<f64>,
    /// Start headings, evenly spaced (replaces the axis).
    #[arg(long)]
    headings: Option<usize>,
    /// Lamp heights [m] (replaces the axis).
    #[arg(long, value_delimiter = ',')]
    heights: Vec<f64>,
    /// Relative noise levels, fractions (0.01 = 1 %; replaces the axis, full product).
    #[arg(long, value_delimiter = ',')]
    noise_rel: Vec<f64>,
    /// Absolute noise floors [lx] (replaces the axis, full product).
    #[arg(long, value_delimiter = ',')]
    noise_abs: Vec<f64>,
    /// Actuator lags [s] (replaces the axis, full product).
    #[arg(long, value_delimiter = ',')]
    lags: Vec<f64>,
    /// Noise seeds 1..=N (replaces the axis).
    #[arg(long)]
    seeds: Option<u64>,
    /// Motor paths (opencr, xl430; replaces the axis).
    #[arg(long, value_delimiter = ',')]
    motors: Vec<String>,
    /// Run every motor path on every scenario (full factorial) instead of alternating them.
    #[arg(long)]
    every_motor: bool,
    /// Simulated seconds per run.
    #[arg(long, default_value_t = 120.0)]
    horizon: f64,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Print the per-condition table too.
    #[arg(long)]
    conditions: bool,
    /// Directory for matrix.json, matrix.png and direction.png (the estimate's direction
    /// error, per design).
    #[arg(long, default_value = "out/matrix")]
    out: PathBuf,
    /// Skip the figure.
    #[arg(long)]
    no_plot: bool,
    #[command(flatten)]
    stack: StackArgs,
}

fn motor(name: &str) -> Result<MotorKind> {
    match MotorKind::ALL.into_iter().find(|m| m.name() == name) {
        Some(m) => Ok(m),
        None => bail!("--motors: unknown motor path {name:?} (opencr, xl430)"),
    }
}

/// The axes the flags ask for.
fn axes(args: &Args) -> Result<Axes> {
    let mut a = if args.quick {
        Axes::quick()
    } else if args.extended {
        Axes::extended()
    } else {
        Axes::full()
    };
    a.horizon_s = args.horizon;
    if !(args.horizon.is_finite() && args.horizon > 0.0) {
        bail!("--horizon must be > 0 s, got {}", args.horizon);
    }
    if !args.distances.is_empty() {
        a.distances_m = args.distances.clone();
    }
    if let Some(n) = args.headings {
        a.set_headings(n);
    }
    if !args.heights.is_empty() {
        a.heights_m = args.heights.clone();
    }
    let noise_axes = !(args.noise_rel.is_empty() && args.noise_abs.is_empty() && args.lags.is_empty());
    if noise_axes {
        // An explicit noise, floor or lag axis means the full product of the three.
        a.corners.clear();
        let full = if args.extended { Axes::extended() } else { Axes::full() };
        a.noise_rel = if args.noise_rel.is_empty() { full.noise_rel } else { args.noise_rel.clone() };
        a.noise_abs_lx = if args.noise_abs.is_empty() { full.noise_abs_lx } else { args.noise_abs.clone() };
        a.lags_s = if args.lags.is_empty() { full.lags_s } else { args.lags.clone() };
    }
    if !args.ambient.is_empty() {
        if let Some(bad) = args.ambient.iter().find(|f| !(0.0..1.0).contains(*f)) {
            bail!("--ambient: each level is a fraction of the peak in [0, 1), got {bad}");
        }
        a.ambient_fractions = args.ambient.clone();
    }
    if let Some(n) = args.seeds {
        a.seeds = (1..=n.max(1)).collect();
    }
    if !args.motors.is_empty() {
        a.motors = args.motors.iter().map(|m| motor(m)).collect::<Result<_>>()?;
    }
    if args.every_motor {
        a.motor_rule = MotorRule::Every;
    }
    Ok(a)
}

fn opt_s(v: Option<f64>, horizon_s: f64) -> String {
    v.map_or_else(|| format!(">{horizon_s:.0}"), |t| format!("{t:.1}"))
}

fn opt_deg(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_owned(), |d| format!("{d:.0}"))
}

fn row(name: &str, a: &Aggregate, horizon_s: f64) -> String {
    format!(
        "{name:<28} {:>5}/{:<5} {:>6.1} % {:>7} {:>7} {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>6.2} {:>5} {:>5} {:>5} {:>6} {:>5} {:>5}",
        a.settled,
        a.runs,
        100.0 * a.settled_fraction,
        opt_s(a.worst_settle_s, horizon_s),
        opt_s(a.median_settle_s, horizon_s),
        a.median_final_distance_m,
        a.worst_final_distance_m,
        a.median_residual_ptp_m,
        a.worst_residual_ptp_m,
        a.peak_demand_ratio,
        opt_deg(a.dir_err_pooled_median_deg),
        opt_deg(a.dir_err_pooled_p90_deg),
        a.found_at_end,
        a.found_max_distance_m.map_or_else(|| "-".to_owned(), |d| format!("{d:.3}")),
        a.settled_found_still,
        a.runs_with_stale,
    )
}

const HEADER: &str = "design / condition             settled      frac   worst  median  final~  final^  resid~  resid^ demand  dir~  dir9 found fdist^ still stale";

/// The tables for a person.
pub(crate) fn print_tables(m: &MatrixResult, with_conditions: bool) {
    let h = m.axes.horizon_s;
    println!("{HEADER}");
    for d in &m.designs {
        println!("{}", row(&d.label, &d.overall, h));
    }
    println!(
        "  (times in s, '>{h:.0}' = some run never settled; final/resid in m, ~ median, ^ worst; demand = peak / \
         limits; dir = estimate's angle to the true gradient outside {:.2} m, pooled median and p90, deg; found = runs reporting found at the end, fdist^ = farthest from the lamp while \
         reporting found, m; still = settled runs found at the end within 0.05 m since; stale = runs stopped at least once on stale or frozen input)",
        m.converge_radius_m
    );
    for d in &m.designs {
        let pick: Vec<_> =
            d.conditions.iter().filter(|c| with_conditions || c.axis == "distance_m" || c.axis == "target").collect();
        println!("{}:", d.label);
        for c in pick {
            println!("{}", row(&format!("  {}={}", c.axis, c.level), &c.agg, h));
        }
    }
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let axes = axes(args)?;
    let presets: Vec<Preset> = args.preset.iter().map(|p| Preset::load(p)).collect::<Result<_, _>>()?;
    let with_name = presets.len() > 1;
    let designs: Vec<Option<Design>> =
        if args.design.is_empty() { vec![None] } else { args.design.iter().copied().map(Some).collect() };
    let entries: Vec<Entry> =
        presets.iter().flat_map(|p| designs.iter().map(move |&d| Entry::new(p, d, with_name))).collect();
    let runner = match presets.first() {
        Some(p) => args.stack.runner(p),
        None => bail!("--preset: give at least one"),
    };
    println!("matrix: {} design(s) x {} ({})", entries.len(), axes.describe(), runner.name());
    let start = Instant::now();
    let m = run_matrix(runner.as_ref(), &entries, &axes, args.threads)?;
    let wall_s = start.elapsed().as_secs_f64();
    println!("{} runs in {wall_s:.1} s on {} threads", m.runs.len(), m.threads);
    print_tables(&m, args.conditions);
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let path = args.out.join("matrix.json");
    let json = serde_json::to_string(&m)?;
    std::fs::write(&path, json + "\n").with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {}", path.display());
    if !args.no_plot {
        let png = args.out.join("matrix.png");
        lightseek_sim::matrix_plot::draw(&png, &m)?;
        println!("wrote {}", png.display());
        let png = args.out.join("direction.png");
        lightseek_sim::direction_plot::draw(&png, &m)?;
        println!("wrote {}", png.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    fn parse(words: &[&str]) -> Args {
        Cli::parse_from(std::iter::once("matrix").chain(words.iter().copied())).args
    }

    #[test]
    fn the_default_is_the_issues_matrix_and_quick_its_subset() {
        assert_eq!(axes(&parse(&[])).unwrap().specs().len(), 3645);
        assert_eq!(axes(&parse(&["--quick"])).unwrap().specs().len(), 90);
        assert_eq!(axes(&parse(&["--extended"])).unwrap().specs().len(), 9720);
        assert_eq!(axes(&parse(&["--ambient", "0.05,0.2"])).unwrap().specs().len(), 7290);
        assert!(axes(&parse(&["--ambient", "1.5"])).is_err());
        assert_eq!(axes(&parse(&["--quick", "--every-motor"])).unwrap().specs().len(), 180);
        // A noise axis given on the command line means the full product of noise x floor x lag.
        assert_eq!(axes(&parse(&["--quick", "--noise-abs", "0,10"])).unwrap().specs().len(), 45 * 3 * 2 * 3);
        assert!(axes(&parse(&["--motors", "opencr,l298"])).is_err());
        assert!(axes(&parse(&["--horizon", "0"])).is_err());
    }

    #[test]
    fn a_tiny_matrix_runs_and_writes_valid_json() {
        let dir = std::env::temp_dir().join(format!("lightseek-matrix-test-{}", std::process::id()));
        let out = dir.to_string_lossy().into_owned();
        let args = parse(&[
            "--quick",
            "--design",
            "gekf,classic",
            "--distances",
            "1",
            "--headings",
            "2",
            "--heights",
            "0.5",
            "--horizon",
            "20",
            "--threads",
            "2",
            "--out",
            &out,
        ]);
        run(&args).unwrap();
        let text = std::fs::read_to_string(dir.join("matrix.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        // 1 distance x 2 headings x 1 height x 2 corners x 1 seed, for each of 2 designs.
        assert_eq!(v["runs"].as_array().unwrap().len(), 8);
        let designs = v["designs"].as_array().unwrap();
        assert_eq!(designs.len(), 2);
        assert_eq!(designs[0]["label"], "gekf");
        assert_eq!(designs[1]["label"], "classic");
        for d in designs {
            let o = &d["overall"];
            assert_eq!(o["runs"], 4);
            let frac = o["settled_fraction"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&frac));
            assert!(o["peak_demand_ratio"].as_f64().unwrap() > 0.0);
            assert!(d["conditions"].as_array().unwrap().iter().any(|c| c["axis"] == "distance_m"));
        }
        let run0 = &v["runs"][0];
        assert_eq!(run0["spec"]["distance_m"], 1.0);
        assert!(run0["final_distance_m"].as_f64().unwrap() < 1.5);
        assert!(v["plan"].as_str().unwrap().ends_with("4 runs"), "{}", v["plan"]);
        assert!(dir.join("matrix.png").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
