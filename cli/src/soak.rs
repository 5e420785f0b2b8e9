//! `lightseek soak`: one long loopback run in which random processes are killed with SIGKILL
//! and restarted as systemd would, N times. Reports the worst stop latency per process, every
//! restart, and any iceoryx2 state left behind in /dev/shm or /tmp/iceoryx2.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek::stack::{Proc, Stack, StackConfig};
use lightseek::truth::{self, resume_latency_ms, stop_latency_ms};
use lightseek_bus::{ServiceNames, monotonic_ns};
use lightseek_tb3::MotorKind;
use rand::Rng;
use rand::SeedableRng;
use serde::Serialize;

#[derive(clap::Args)]
pub struct Args {
    /// How many kills.
    #[arg(long, default_value_t = 100)]
    kills: u32,
    /// Seconds the stack runs between a restart and the next kill.
    #[arg(long, default_value_t = 2.0)]
    interval: f64,
    /// Seconds a killed process stays down before its restart (systemd's RestartSec=).
    #[arg(long, default_value_t = 1.0)]
    restart_delay: f64,
    /// Motor device the simulated robot exposes: opencr or xl430.
    #[arg(long, default_value_t = MotorKind::Opencr)]
    motor: MotorKind,
    /// Seed of the choice of victims.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory: soak.json, and the logs of the run.
    #[arg(long, default_value = "out/soak")]
    out: PathBuf,
}

#[derive(Debug, Serialize)]
struct Kill {
    process: &'static str,
    at_s: f64,
    stop_latency_ms: Option<f64>,
    resume_after_restart_ms: Option<f64>,
}

#[derive(Debug, Serialize)]
struct SoakReport {
    kills: usize,
    worst_stop_latency_ms: BTreeMap<&'static str, f64>,
    stop_bound_ms: BTreeMap<&'static str, f64>,
    over_bound: usize,
    never_stopped: usize,
    worst_resume_ms: Option<f64>,
    restarts: BTreeMap<&'static str, u32>,
    leaked_shm: Vec<String>,
    leaked_iceoryx2: Vec<String>,
    events: Vec<Kill>,
}

/// The stop bound each process' downstream watchdog promises.
fn bound_ms(p: Proc) -> f64 {
    match p {
        Proc::Daemon | Proc::SensorDriver => 250.0,
        Proc::MotorBridge => 600.0,
        Proc::Sim => f64::INFINITY,
    }
}

/// Every path under `dir` (iceoryx2 names its files by hashes, not by service prefix).
fn entries(dir: &Path) -> std::collections::BTreeSet<String> {
    let mut out = std::collections::BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd.flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path.clone());
            }
            out.insert(path.display().to_string());
        }
    }
    out
}

pub fn run(args: &Args) -> Result<()> {
    if args.kills == 0 || !(args.interval > 0.0 && args.restart_delay >= 0.0) {
        bail!("--kills must be >= 1, --interval > 0 and --restart-delay >= 0");
    }
    let bin_dir = std::env::current_exe()?.parent().context("no directory for the lightseek binary")?.to_path_buf();
    let names = ServiceNames::unique("lightseek-soak")?;
    let cfg = StackConfig {
        bin_dir,
        run_dir: args.out.join("logs"),
        prefix: names.prefix().to_owned(),
        motor: args.motor,
        preset: "tb3".to_owned(),
        design: None,
        seed: Some(args.seed),
        start_heading_rad: None,
        faults: None,
        log_level: "info".to_owned(),
        timing: false,
    };
    std::fs::remove_dir_all(&cfg.run_dir).ok(); // the previous run's logs, if any
    // What iceoryx2 state exists before: anything new after the run is a leak (run the soak
    // alone on the machine for this figure to mean something).
    let (shm_before, iox_before) = (entries(Path::new("/dev/shm")), entries(Path::new("/tmp/iceoryx2")));
    let mut stack = Stack::start(cfg.clone())?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(args.seed);
    let victims = [Proc::Daemon, Proc::SensorDriver, Proc::MotorBridge];
    let start = Instant::now();
    let t0 = monotonic_ns();
    let mut plan = Vec::new();
    std::thread::sleep(Duration::from_secs(5));
    for i in 0..args.kills {
        let p = victims[rng.random_range(0..victims.len())];
        let killed = monotonic_ns();
        stack.kill(p, libc::SIGKILL);
        std::thread::sleep(Duration::from_secs_f64(args.restart_delay));
        let restarted = monotonic_ns();
        stack.restart(p)?;
        plan.push((p, killed, restarted));
        let end = Instant::now() + Duration::from_secs_f64(args.interval);
        while Instant::now() < end {
            std::thread::sleep(Duration::from_millis(50));
            for (q, status) in stack.exited() {
                // A crash (not one of ours): restart it too, as systemd would, and note it.
                eprintln!("{} exited by itself ({status}); restarting", q.binary());
                stack.restart(q)?;
            }
        }
        print!("\r  kill {}/{} ({})        ", i + 1, args.kills, p.binary());
        std::io::Write::flush(&mut std::io::stdout())?;
    }
    println!();
    let restarts: BTreeMap<&'static str, u32> =
        Proc::ALL.iter().zip(stack.restarts).map(|(p, n)| (p.binary(), n)).collect();
    stack.stop();
    drop(stack);
    let rows = truth::read(&cfg.truth_csv()).with_context(|| format!("reading {}", cfg.truth_csv().display()))?;

    let mut events = Vec::new();
    let mut worst: BTreeMap<&'static str, f64> = BTreeMap::new();
    let (mut over, mut never) = (0, 0);
    let mut worst_resume: Option<f64> = None;
    for (p, killed, restarted) in &plan {
        let stop = stop_latency_ms(&rows, *killed, *restarted);
        let resume = resume_latency_ms(&rows, *restarted);
        match stop {
            Some(ms) => {
                let w = worst.entry(p.binary()).or_insert(0.0);
                *w = w.max(ms);
                if ms > bound_ms(*p) + 10.0 {
                    over += 1;
                }
            }
            None => never += 1,
        }
        if let Some(r) = resume {
            worst_resume = Some(worst_resume.map_or(r, |w: f64| w.max(r)));
        }
        events.push(Kill {
            process: p.binary(),
            at_s: (*killed - t0) as f64 * 1e-9,
            stop_latency_ms: stop,
            resume_after_restart_ms: resume,
        });
    }
    let report = SoakReport {
        kills: plan.len(),
        worst_stop_latency_ms: worst,
        stop_bound_ms: victims.iter().map(|p| (p.binary(), bound_ms(*p))).collect(),
        over_bound: over,
        never_stopped: never,
        worst_resume_ms: worst_resume,
        restarts,
        leaked_shm: entries(Path::new("/dev/shm")).difference(&shm_before).cloned().collect(),
        leaked_iceoryx2: entries(Path::new("/tmp/iceoryx2")).difference(&iox_before).cloned().collect(),
        events,
    };
    std::fs::create_dir_all(&args.out)?;
    std::fs::write(args.out.join("soak.json"), serde_json::to_string_pretty(&report)? + "\n")?;
    println!(
        "soak: {} kills in {:.0} s; worst stop latency {:?} (bounds {:?}); {} over the bound, {} never stopped; \
         worst resume after restart {:.0} ms; restarts {:?}; leaked: {} in /dev/shm, {} in /tmp/iceoryx2",
        report.kills,
        start.elapsed().as_secs_f64(),
        report.worst_stop_latency_ms,
        report.stop_bound_ms,
        report.over_bound,
        report.never_stopped,
        report.worst_resume_ms.unwrap_or(f64::NAN),
        report.restarts,
        report.leaked_shm.len(),
        report.leaked_iceoryx2.len()
    );
    println!("report: {}", args.out.join("soak.json").display());
    Ok(())
}
