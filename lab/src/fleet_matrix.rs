//! `lightseek-lab fleet-matrix`: issue 26's fleet matrix (item 5) on the deterministic harness,
//! in parallel: every scenario alone (no link) and linked (never cut, or cut for 1 s, 10 s or
//! for good at a time the seed draws), and the table of the targets (docs/fleet.md).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use lightseek_harness::fleet::matrix::{
    FleetAxes, FleetOutcome, FleetRun, Formation, LinkMode, SETTLED_RADIUS_M, run_fleet,
};
use lightseek_harness::mission::prepared;
use lightseek_sim::{Preset, RunOptions};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Formations (line, triangle).
    #[arg(long, value_delimiter = ',', default_value = "line,triangle")]
    formations: Vec<String>,
    /// Start headings, evenly spaced from 0 (every robot alike).
    #[arg(long, default_value_t = 5)]
    headings: usize,
    /// Lamp heights [m].
    #[arg(long, value_delimiter = ',', default_value = "0.3,0.5,0.8")]
    heights: Vec<f64>,
    /// Noise corners as rel:abs (fraction : lx).
    #[arg(long, value_delimiter = ',', default_value = "0.01:0,0.02:5,0.03:10")]
    noise: Vec<String>,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Link modes (alone, linked, cut1, cut10, cut-for-good); alone always runs (the baseline).
    #[arg(long, value_delimiter = ',', default_value = "linked,cut1,cut10,cut-for-good")]
    modes: Vec<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Print every run.
    #[arg(long)]
    runs: bool,
}

fn mode(name: &str) -> Result<LinkMode> {
    Ok(match name {
        "alone" => LinkMode::Alone,
        "linked" => LinkMode::Linked,
        "cut1" => LinkMode::Cut(Some(1_000_000_000)),
        "cut10" => LinkMode::Cut(Some(10_000_000_000)),
        "cut-for-good" => LinkMode::Cut(None),
        other => bail!("--modes: unknown mode {other:?} (alone, linked, cut1, cut10, cut-for-good)"),
    })
}

fn axes(args: &Args) -> Result<FleetAxes> {
    let mut a = FleetAxes::full();
    a.formations = args
        .formations
        .iter()
        .map(|f| match f.as_str() {
            "line" => Ok(Formation::Line),
            "triangle" => Ok(Formation::Triangle),
            other => bail!("--formations: unknown formation {other:?} (line, triangle)"),
        })
        .collect::<Result<_>>()?;
    a.headings_rad =
        (0..args.headings.max(1)).map(|i| std::f64::consts::TAU * i as f64 / args.headings as f64).collect();
    a.heights_m = args.heights.clone();
    a.noise = args
        .noise
        .iter()
        .map(|c| {
            let (r, f) = c.split_once(':').with_context(|| format!("--noise: {c:?} is not rel:abs"))?;
            Ok((r.parse::<f64>().context("--noise rel")?, f.parse::<f64>().context("--noise abs")?))
        })
        .collect::<Result<_>>()?;
    a.seeds = (1..=args.seeds.max(1)).collect();
    Ok(a)
}

/// Every run of `runs` on `threads` workers, in order.
fn run_all(base: &Preset, runs: &[FleetRun], threads: usize) -> Result<Vec<FleetOutcome>> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<FleetOutcome>>> = Mutex::new(vec![None; runs.len()]);
    let failed: Mutex<Option<String>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(run) = runs.get(i) else { break };
                    match run_fleet(base, run) {
                        Ok(o) => {
                            if let Ok(mut v) = out.lock() {
                                v[i] = Some(o);
                            }
                        }
                        Err(e) => {
                            if let Ok(mut f) = failed.lock() {
                                *f = Some(format!("{run:?}: {e}"));
                            }
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failed.into_inner().ok().flatten() {
        bail!("a run failed: {e}");
    }
    Ok(out.into_inner().map_err(|_| anyhow::anyhow!("a worker panicked"))?.into_iter().flatten().collect())
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

fn cell(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.1}"))
}

/// What one mode's runs did, against the same scenarios alone.
fn row(name: &str, runs: &[FleetOutcome], alone: &[FleetOutcome]) -> String {
    let n = runs.len();
    // Unarrived counts as the horizon (a lower bound on the time) in the medians.
    let first = median(runs.iter().map(|o| o.first_arrival_s.unwrap_or(f64::INFINITY).min(60.0)).collect());
    let single = median(alone.iter().flat_map(|o| o.arrived_s.iter().map(|a| a.unwrap_or(60.0))).collect());
    let ratios: Vec<f64> = runs
        .iter()
        .zip(alone)
        .filter_map(|(o, a)| {
            let s = median(a.arrived_s.iter().map(|x| x.unwrap_or(60.0)).collect())?;
            Some(o.first_arrival_s.unwrap_or(60.0) / s)
        })
        .collect();
    let all_in = runs.iter().filter(|o| o.final_distance_m.iter().all(|d| *d <= SETTLED_RADIUS_M)).count();
    let robots_in = runs.iter().flat_map(|o| &o.final_distance_m).filter(|d| **d <= SETTLED_RADIUS_M).count();
    let min_sep = runs.iter().map(|o| o.min_sensor_m).fold(f64::INFINITY, f64::min);
    let below = runs.iter().filter(|o| o.min_sensor_m < 0.30).count();
    let contact_runs = runs.iter().filter(|o| o.contacts > 0).count();
    let still = runs.iter().map(|o| o.longest_still_far_s).fold(0.0, f64::max);
    let far = runs.iter().map(|o| o.max_distance_after_10s_m).fold(0.0, f64::max);
    let worst_final = runs.iter().flat_map(|o| o.final_distance_m.iter().copied()).fold(0.0, f64::max);
    format!(
        "| {name} | {n} | {} | {} | {} | {:.1} % ({:.1} % of robots) | {:.3} | {below} | {contact_runs} | {still:.1} | {far:.2} | {worst_final:.2} |",
        cell(first),
        cell(single),
        median(ratios).map_or("-".into(), |r| format!("{r:.2}")),
        100.0 * all_in as f64 / n.max(1) as f64,
        100.0 * robots_in as f64 / (3 * n).max(1) as f64,
        min_sep,
    )
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let axes = axes(args)?;
    let modes: Vec<LinkMode> = args.modes.iter().map(|m| mode(m)).collect::<Result<_>>()?;
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let base = prepared(&Preset::load("tb3")?, &RunOptions { duration_s: Some(60.0), ..RunOptions::default() });
    let started = Instant::now();
    let alone_runs = axes.runs(LinkMode::Alone);
    eprintln!("{} scenarios x ({} modes + alone) on {threads} threads", alone_runs.len(), modes.len());
    let alone = run_all(&base, &alone_runs, threads)?;
    println!(
        "| mode | runs | median first within 0.10 m (s) | median single robot (s) | median ratio first/single (same start) | every robot within 0.5 m at 60 s | min sensor separation (m) | runs below 0.30 m | runs with contacts | longest still > 0.5 m from the lamp (s) | largest distance after 10 s (m) | worst final distance (m) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    println!("{}", row("alone", &alone, &alone));
    let mut all = Vec::new();
    for m in &modes {
        let runs = run_all(&base, &axes.runs(*m), threads)?;
        println!("{}", row(m.name(), &runs, &alone));
        all.push((*m, runs));
    }
    if args.runs {
        for (m, runs) in &all {
            for (o, a) in runs.iter().zip(&alone) {
                let r = &o.run;
                println!(
                    "{} {:?} h={:.0}deg lamp={} noise={}+{} seed={} cut={:?} first={} alone={:?} final={:.2?} minsep={:.3} contacts={} still={:.1}",
                    m.name(),
                    r.formation,
                    r.heading_rad.to_degrees(),
                    r.height_m,
                    r.noise_rel,
                    r.noise_abs_lx,
                    r.seed,
                    o.cut.map(|c| c.from_ns as f64 * 1e-9),
                    cell(o.first_arrival_s),
                    a.arrived_s,
                    o.final_distance_m,
                    o.min_sensor_m,
                    o.contacts,
                    o.longest_still_far_s
                );
            }
        }
    }
    eprintln!("{:.1} s wall", started.elapsed().as_secs_f64());
    Ok(())
}
