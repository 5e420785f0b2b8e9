//! `lightseek-lab explore`: seeded missions of the whole stack (on the deterministic harness) with
//! random fault schedules, every invariant checked after every step; each failure shrunk to
//! a small schedule and printed with the command that reruns it (docs/deterministic.md,
//! "Fault exploration").

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{Result, bail};
use lightseek_harness::explore::{Explorer, Invariant, Schedule, Verdict, shrink};
use lightseek_sim::Preset;
use lightseek_tb3::MotorKind;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// How many seeds to run.
    #[arg(long, default_value_t = 100)]
    seeds: u64,
    /// The first seed (seeds S, S+1, ...).
    #[arg(long, default_value_t = 0)]
    seed_start: u64,
    /// Simulated seconds per mission (faults end 15 s before it).
    #[arg(long, default_value_t = 60.0)]
    duration: f64,
    /// The scenario (a TB3 preset, name or TOML path).
    #[arg(long, default_value = "tb3")]
    preset: String,
    /// Motor device the simulated robot exposes: opencr or xl430; default: the preset's.
    #[arg(long)]
    motor: Option<MotorKind>,
    /// Worker threads; default: every core.
    #[arg(long)]
    threads: Option<usize>,
    /// Run this schedule (`T:kind:DUR,...`, as a failure prints it) instead of each seed's own.
    #[arg(long)]
    schedule: Option<String>,
    /// Missions a failure's shrinking may run.
    #[arg(long, default_value_t = 60)]
    shrink_runs: usize,
    /// Failures shrunk and printed in full (the others listed by seed).
    #[arg(long, default_value_t = 10)]
    show: usize,
}

/// Runs `f` over `items` on `threads` workers, results in item order.
fn par_map<T: Sync, R: Send>(items: &[T], threads: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let next = AtomicU64::new(0);
    let out: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::with_capacity(items.len()));
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed) as usize;
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    if let Ok(mut o) = out.lock() {
                        o.push((i, r));
                    }
                }
            });
        }
    });
    let mut out = out.into_inner().unwrap_or_else(|e| e.into_inner());
    out.sort_by_key(|(i, _)| *i);
    out.into_iter().map(|(_, r)| r).collect()
}

fn rerun_command(args: &Args, v: &Verdict) -> String {
    let mut cmd = format!(
        "lightseek-lab explore --seeds 1 --seed-start {} --duration {} --preset {}",
        v.seed, args.duration, args.preset
    );
    if let Some(m) = args.motor {
        cmd.push_str(&format!(" --motor {m}"));
    }
    cmd.push_str(&format!(" --schedule '{}'", v.schedule));
    cmd
}

pub(crate) fn run(args: &Args) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!("--duration must be > 0 s");
    }
    let mut explorer = Explorer::new(Preset::load(&args.preset)?, args.duration);
    explorer.motor = args.motor;
    let fixed = args.schedule.as_deref().map(Schedule::parse).transpose()?;
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let seeds: Vec<u64> = (args.seed_start..args.seed_start.saturating_add(args.seeds)).collect();
    println!(
        "exploring {} seeds from {} ({} s missions, preset {}, {} threads)",
        seeds.len(),
        args.seed_start,
        args.duration,
        args.preset,
        threads
    );
    let started = Instant::now();
    let results = par_map(&seeds, threads, |&seed| match &fixed {
        Some(s) => explorer.run(seed, s),
        None => explorer.run_seed(seed),
    });
    let wall_s = started.elapsed().as_secs_f64();
    let mut failures = Vec::new();
    let mut errors = 0;
    let (mut checks, mut polls, mut faults, mut restarts, mut voided) = ([0_u64; 5], 0_u64, 0_usize, 0_u64, 0_u64);
    for (seed, r) in seeds.iter().zip(results) {
        match r {
            Ok(v) => {
                for (c, n) in checks.iter_mut().zip(v.checks) {
                    *c += n;
                }
                voided += v.voided;
                polls += v.polls;
                faults += v.schedule.items.len();
                restarts += v.restarts;
                if !v.passed() {
                    failures.push(v);
                }
            }
            Err(e) => {
                errors += 1;
                println!("seed {seed}: the mission could not run: {e}");
            }
        }
    }
    let runs = seeds.len() as f64;
    println!(
        "{} missions ({:.0} simulated s) in {wall_s:.1} s: {:.1} runs/s, {:.0} simulated s per wall s",
        seeds.len(),
        runs * args.duration,
        runs / wall_s.max(1e-9),
        runs * args.duration / wall_s.max(1e-9)
    );
    let per: Vec<String> = Invariant::ALL.iter().zip(checks).map(|(i, n)| format!("{} {n}", i.name())).collect();
    println!(
        "{faults} faults injected, {} invariant checks ({}; {voided} counter checks void: another fault hid them), {polls} polls, {restarts} supervisor restarts",
        checks.iter().sum::<u64>(),
        per.join(", ")
    );
    println!("{} failed, {errors} could not run", failures.len());
    for inv in Invariant::ALL {
        let n = failures.iter().filter(|v| v.violations.iter().any(|x| x.invariant == inv)).count();
        if n > 0 {
            println!("  {}: {n} seeds", inv.name());
        }
    }
    let shown: Vec<&Verdict> = failures.iter().take(args.show).collect();
    let shrunk = par_map(&shown, threads, |v| shrink(&explorer, v, args.shrink_runs));
    for (v, s) in shown.iter().zip(shrunk) {
        println!("\nFAIL seed {} with {} faults: {}", v.seed, v.schedule.items.len(), v.schedule);
        for x in &v.violations {
            println!("  {} at {:.3} s: {}", x.invariant.name(), x.t_s, x.detail);
        }
        match s {
            Ok(s) => {
                let w = &s.verdict;
                println!(
                    "  shrunk in {} runs to {} faults, still {}:",
                    s.runs,
                    w.schedule.items.len(),
                    s.invariant.name()
                );
                for x in w.violations.iter().filter(|x| x.invariant == s.invariant) {
                    println!("    at {:.3} s: {}", x.t_s, x.detail);
                }
                println!("  rerun: {}", rerun_command(args, w));
            }
            Err(e) => println!("  shrinking failed: {e}"),
        }
    }
    if failures.len() > shown.len() {
        let rest: Vec<String> = failures.iter().skip(shown.len()).map(|v| v.seed.to_string()).collect();
        println!("\nalso failed: seeds {}", rest.join(", "));
    }
    if !failures.is_empty() || errors > 0 {
        bail!("{} of {} missions broke an invariant, {errors} could not run", failures.len(), seeds.len());
    }
    Ok(())
}
