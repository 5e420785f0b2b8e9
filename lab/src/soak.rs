//! `lightseek-lab soak`: one long loopback run in which random processes are killed with SIGKILL
//! and restarted as systemd would, N times. Reports the worst stop latency per process, every
//! restart, and any iceoryx2 state left behind in /dev/shm or /tmp/iceoryx2.
//!
//! `--kills 0 --duration S --hogs N` is the false-stop soak: no fault at all for S seconds
//! while N busy threads load the cores; every zeroing of the wheels is then a false stop. It
//! counts them three ways: the bridge's watchdog zeroings and the daemon's stale ticks (their
//! health counters, read off the bus) and the runs of commanded-zero rows in tb3-sim's ground
//! truth; and it measures the gaps between the light samples' read stamps, which is what the
//! daemon's stale-sample timeout judges.
//!
//! The stack runs as deployed (`--sched fifo`, the default): SCHED_FIFO at the priorities of
//! deploy/systemd/'s units, and tb3-sim (the devices' own processors) at FIFO below them, so
//! the hogs load the machine as a build would, at normal priority. `--sched normal` runs every
//! process at the hogs' priority, as a plain user's laptop would.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::payload::counters;
use lightseek_bus::{Health, LightSample, ProcessKind, ServiceNames, TopicSubscriber, create_node};
use lightseek_lab_stack::stack::{Proc, Scheduling, Stack, StackConfig, StackOptions};
use lightseek_lab_stack::truth::{self, resume_latency_ms, stop_latency_ms};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_tb3::MotorKind;
use rand::Rng;
use rand::SeedableRng;
use serde::Serialize;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// How many kills; 0 runs the false-stop soak for --duration seconds.
    #[arg(long, default_value_t = 100)]
    kills: u32,
    /// Seconds of the false-stop soak (--kills 0).
    #[arg(long, default_value_t = 1800.0)]
    duration: f64,
    /// Busy threads loading the cores during the run (one per core: 2 on this machine).
    #[arg(long, default_value_t = 0)]
    hogs: u32,
    /// The stack's scheduler: `fifo` as deployed (SCHED_FIFO at the units' priorities, when
    /// the OS permits it: root or an RLIMIT_RTPRIO), or `normal`, the hogs' own priority.
    #[arg(long, value_enum, default_value_t = Scheduling::AsDeployed)]
    sched: Scheduling,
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

/// Zeroings no fault caused (`--kills 0`): each should be 0.
#[derive(Debug, Default, Serialize)]
struct FalseStops {
    /// The bridge's command-watchdog zeroings (its health counter).
    bridge_watchdog_zeroings: u64,
    /// Ticks the daemon commanded zero for stale or departed light input (its health counter).
    daemon_stale_ticks: u64,
    /// Runs of commanded-zero rows in the ground truth after the start-up.
    truth_zero_runs: usize,
    /// The longest such run, ms.
    truth_longest_zero_ms: f64,
    /// Health records seen from the daemon and the bridge (the counters come from the last).
    health_records: u64,
    /// The gaps between consecutive light samples' read stamps.
    light_gaps: LightGaps,
}

/// Gaps between the read stamps of consecutive light samples (seq n and n+1) after the
/// start-up: the daemon's stale-sample timeout judges these (plus the delivery).
#[derive(Debug, Default, Serialize)]
struct LightGaps {
    /// Consecutive pairs measured.
    pairs: u64,
    /// Samples the soak itself missed (its own buffer overran): those pairs are not measured.
    missed: u64,
    /// The longest gap, ms.
    max_ms: f64,
    /// How many gaps were longer than each bound in ms (the tb3 preset's timeout is 60).
    over_ms: BTreeMap<u32, u64>,
    /// The longest gaps (at most [`WORST_GAPS`]), each split by tb3-sim's timing log into
    /// the device's side and the reading side.
    worst: Vec<Gap>,
}

/// One long gap between two consecutive samples.
#[derive(Debug, Clone, Serialize)]
struct Gap {
    /// Seconds since the soak started.
    at_s: f64,
    /// The read stamps' difference, ms.
    gap_ms: f64,
    /// When tb3-sim wrote the two lines into the pty, their difference, ms (the device's
    /// share: a late world loop); `None` if the timing log lacks a line.
    written_gap_ms: Option<f64>,
    /// From the later line's write to its read stamp, ms (the reading side's share: the
    /// pty's kernel worker and the sensor-driver).
    read_delay_ms: Option<f64>,
    #[serde(skip)]
    device_seq: (u32, u32),
    #[serde(skip)]
    t_read_ns: u64,
}

/// How many of the longest gaps the report splits.
const WORST_GAPS: usize = 20;

/// Bounds the gap counts are given for, ms: a 50 Hz sensor's 2 periods, 3 (the tb3 preset's
/// timeout), 5 and 10.
const GAP_BOUNDS_MS: [u32; 4] = [40, 60, 100, 200];

/// Every light sample's read stamp, off the bus.
struct LightWatch {
    sub: TopicSubscriber<LightSample>,
    /// seq, read stamp and device seq of the previous sample.
    last: Option<(u64, u64, u32)>,
    t0_ns: u64,
    from_ns: u64,
    gaps: LightGaps,
}

impl LightWatch {
    fn pump(&mut self) -> Result<()> {
        while let Some(s) = self.sub.receive()? {
            if let Some((seq, t, device_seq)) = self.last
                && s.t_read_ns >= self.from_ns
            {
                if s.seq == seq + 1 {
                    let gap_ms = s.t_read_ns.saturating_sub(t) as f64 * 1e-6;
                    self.gaps.pairs += 1;
                    self.gaps.max_ms = self.gaps.max_ms.max(gap_ms);
                    for b in GAP_BOUNDS_MS.iter().filter(|b| gap_ms > f64::from(**b)) {
                        *self.gaps.over_ms.entry(*b).or_insert(0) += 1;
                    }
                    if gap_ms > f64::from(GAP_BOUNDS_MS[0]) {
                        self.gaps.worst.push(Gap {
                            at_s: s.t_read_ns.saturating_sub(self.t0_ns) as f64 * 1e-9,
                            gap_ms,
                            written_gap_ms: None,
                            read_delay_ms: None,
                            device_seq: (device_seq, s.device_seq),
                            t_read_ns: s.t_read_ns,
                        });
                        self.gaps.worst.sort_by(|a, b| b.gap_ms.total_cmp(&a.gap_ms));
                        self.gaps.worst.truncate(WORST_GAPS);
                    }
                } else if s.seq > seq {
                    self.gaps.missed += s.seq - seq - 1;
                }
            }
            self.last = Some((s.seq, s.t_read_ns, s.device_seq));
        }
        Ok(())
    }
}

/// Splits each of the worst gaps by tb3-sim's timing log (when each line went into the pty).
fn split_gaps(gaps: &mut [Gap], timing_csv: &Path) -> Result<()> {
    let text = std::fs::read_to_string(timing_csv).with_context(|| format!("reading {}", timing_csv.display()))?;
    let timing =
        lightseek_tb3_sim::timing::parse(&text).with_context(|| format!("parsing {}", timing_csv.display()))?;
    let written: std::collections::HashMap<u32, u64> = timing.lines.into_iter().collect();
    for g in gaps {
        let (a, b) = (written.get(&g.device_seq.0), written.get(&g.device_seq.1));
        g.written_gap_ms = a.zip(b).map(|(a, b)| b.saturating_sub(*a) as f64 * 1e-6);
        g.read_delay_ms = b.map(|b| g.t_read_ns.saturating_sub(*b) as f64 * 1e-6);
    }
    Ok(())
}

#[derive(Debug, Serialize)]
struct SoakReport {
    duration_s: f64,
    hogs: u32,
    /// `--sched`, and whether the OS granted it.
    sched: Scheduling,
    fifo_refused: Option<String>,
    false_stops: Option<FalseStops>,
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

/// The stop bound after each process' death: 50 ms for the daemon and the sensor-driver (their
/// consumer learns of the death from iceoryx2's dead-node event, issue 14), the OpenCR's 500 ms
/// heartbeat watchdog plus a truth sample for the bridge.
fn bound_ms(p: Proc) -> f64 {
    match p {
        Proc::Daemon | Proc::SensorDriver => 50.0,
        Proc::MotorBridge => 600.0,
        Proc::Sim => f64::INFINITY,
    }
}

/// Busy threads that load the cores until dropped.
struct Hogs {
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl Hogs {
    fn start(n: u32) -> Hogs {
        let stop = Arc::new(AtomicBool::new(false));
        let threads = (0..n)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut x = 0_u64;
                    while !stop.load(Ordering::Relaxed) {
                        for _ in 0..10_000 {
                            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                        }
                    }
                })
            })
            .collect();
        Hogs { stop, threads }
    }
}

impl Drop for Hogs {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            if t.join().is_err() {
                eprintln!("a hog thread panicked");
            }
        }
    }
}

/// The daemon's and the bridge's newest health records, read off the bus.
struct HealthWatch {
    daemon: TopicSubscriber<Health>,
    bridge: TopicSubscriber<Health>,
    last_daemon: Option<Health>,
    last_bridge: Option<Health>,
    records: u64,
    _node: lightseek_bus::iceoryx2::prelude::Node<lightseek_bus::Ipc>,
}

impl HealthWatch {
    fn open(names: &ServiceNames) -> Result<HealthWatch> {
        let node = create_node("lightseek-soak", SignalHandlingMode::Disabled)?;
        Ok(HealthWatch {
            daemon: TopicSubscriber::open(&node, names.health(ProcessKind::Daemon))?,
            bridge: TopicSubscriber::open(&node, names.health(ProcessKind::MotorBridge))?,
            last_daemon: None,
            last_bridge: None,
            records: 0,
            _node: node,
        })
    }

    fn pump(&mut self) -> Result<()> {
        while let Some(h) = self.daemon.receive()? {
            self.last_daemon = Some(h);
            self.records += 1;
        }
        while let Some(h) = self.bridge.receive()? {
            self.last_bridge = Some(h);
            self.records += 1;
        }
        Ok(())
    }
}

/// Runs of commanded-zero rows after `from_ns`: how many, and the longest in ms.
fn zero_runs(rows: &[lightseek_lab_stack::truth::TruthRow], from_ns: u64) -> (usize, f64) {
    let (mut runs, mut longest_ms, mut start) = (0, 0.0_f64, None::<u64>);
    for r in rows.iter().filter(|r| r.mono_ns >= from_ns) {
        match (truth::is_stopped(r), start) {
            (true, None) => {
                runs += 1;
                start = Some(r.mono_ns);
            }
            (false, Some(t)) => {
                longest_ms = longest_ms.max((r.mono_ns - t) as f64 * 1e-6);
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(t), Some(last)) = (start, rows.last()) {
        longest_ms = longest_ms.max(last.mono_ns.saturating_sub(t) as f64 * 1e-6);
    }
    (runs, longest_ms)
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

pub(crate) fn run(args: &Args) -> Result<()> {
    if !(args.interval > 0.0 && args.restart_delay >= 0.0 && args.duration > 0.0) {
        bail!("--interval and --duration must be > 0 and --restart-delay >= 0");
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
        // When each light line went into the pty: splits a long sample gap (split_gaps).
        timing: args.kills == 0,
    };
    std::fs::remove_dir_all(&cfg.run_dir).ok(); // the previous run's logs, if any
    // What iceoryx2 state exists before: anything new after the run is a leak (run the soak
    // alone on the machine for this figure to mean something).
    let (shm_before, iox_before) = (entries(Path::new("/dev/shm")), entries(Path::new("/tmp/iceoryx2")));
    let mut health = HealthWatch::open(&names)?;
    let light_node = create_node("lightseek-soak-light", SignalHandlingMode::Disabled)?;
    let mut light = LightWatch {
        sub: TopicSubscriber::open(&light_node, names.light())?,
        last: None,
        t0_ns: monotonic_ns(),
        from_ns: u64::MAX,
        gaps: LightGaps::default(),
    };
    let scheduling = args.sched;
    let mut stack = Stack::start_with(cfg.clone(), StackOptions { scheduling, ..StackOptions::default() })?;
    if let Some(e) = stack.fifo_refused() {
        eprintln!("SCHED_FIFO refused ({e}): the stack runs under the normal scheduler");
    }
    let _hogs = Hogs::start(args.hogs);
    let mut rng = rand::rngs::StdRng::seed_from_u64(args.seed);
    let victims = [Proc::Daemon, Proc::SensorDriver, Proc::MotorBridge];
    let start = Instant::now();
    let t0 = monotonic_ns();
    let mut plan = Vec::new();
    std::thread::sleep(Duration::from_secs(5));
    let settled_ns = monotonic_ns();
    // Start-up counts (stale ticks before the first sample) are no false stops.
    health.pump()?;
    light.pump()?;
    light.from_ns = settled_ns;
    let baseline = (
        health.last_bridge.map_or(0, |h| h.counters[counters::motor_bridge::WATCHDOG_ZEROINGS]),
        health.last_daemon.map_or(0, |h| h.counters[counters::daemon::STALE_TICKS]),
    );
    if args.kills == 0 {
        let end = Instant::now() + Duration::from_secs_f64(args.duration);
        let mut next_report = Instant::now();
        while Instant::now() < end {
            std::thread::sleep(Duration::from_millis(100));
            health.pump()?;
            light.pump()?;
            if let Some((q, status)) = stack.exited().first() {
                bail!("{} exited during the false-stop soak ({status}); see {}", q.binary(), cfg.log(*q).display());
            }
            if Instant::now() >= next_report {
                print!("\r  {:.0} s of {:.0} s        ", start.elapsed().as_secs_f64() - 5.0, args.duration);
                std::io::Write::flush(&mut std::io::stdout())?;
                next_report += Duration::from_secs(10);
            }
        }
    }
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
            health.pump()?;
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
    let stack_fifo_refused = stack.fifo_refused().map(str::to_owned);
    // The counters as they stand before the stop: the daemon's exit makes the bridge zero
    // (its publisher left), which is no false stop.
    health.pump()?;
    light.pump()?;
    let (last_daemon, last_bridge) = (health.last_daemon, health.last_bridge);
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
    if args.kills == 0 {
        split_gaps(&mut light.gaps.worst, &cfg.timing_log())?;
    }
    let false_stops = (args.kills == 0).then(|| {
        let (truth_zero_runs, truth_longest_zero_ms) = zero_runs(&rows, settled_ns);
        FalseStops {
            bridge_watchdog_zeroings: last_bridge
                .map_or(0, |h| h.counters[counters::motor_bridge::WATCHDOG_ZEROINGS])
                .saturating_sub(baseline.0),
            daemon_stale_ticks: last_daemon
                .map_or(0, |h| h.counters[counters::daemon::STALE_TICKS])
                .saturating_sub(baseline.1),
            truth_zero_runs,
            truth_longest_zero_ms,
            health_records: health.records,
            light_gaps: std::mem::take(&mut light.gaps),
        }
    });
    let report = SoakReport {
        duration_s: start.elapsed().as_secs_f64(),
        hogs: args.hogs,
        sched: args.sched,
        fifo_refused: stack_fifo_refused,
        false_stops,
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
    if let Some(f) = &report.false_stops {
        let g = &f.light_gaps;
        println!(
            "light samples ({} scheduler): {} gaps measured ({} missed by the soak), longest {:.1} ms, over \
             {GAP_BOUNDS_MS:?} ms: {:?}",
            if report.fifo_refused.is_none() && args.sched == Scheduling::AsDeployed { "SCHED_FIFO" } else { "normal" },
            g.pairs,
            g.missed,
            g.max_ms,
            GAP_BOUNDS_MS.map(|b| g.over_ms.get(&b).copied().unwrap_or(0))
        );
        for w in g.worst.iter().take(5) {
            println!(
                "  gap {:.1} ms at {:.0} s: lines written {} ms apart, the later read {} ms after its write",
                w.gap_ms,
                w.at_s,
                w.written_gap_ms.map_or("?".to_owned(), |v| format!("{v:.1}")),
                w.read_delay_ms.map_or("?".to_owned(), |v| format!("{v:.1}"))
            );
        }
        println!(
            "false stops with {} hog thread(s): bridge watchdog zeroings {}, daemon stale ticks {}, zero-command runs in \
             the ground truth {} (longest {:.0} ms), from {} health records",
            args.hogs,
            f.bridge_watchdog_zeroings,
            f.daemon_stale_ticks,
            f.truth_zero_runs,
            f.truth_longest_zero_ms,
            f.health_records
        );
    }
    println!("report: {}", args.out.join("soak.json").display());
    Ok(())
}
