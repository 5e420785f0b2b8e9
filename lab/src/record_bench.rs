//! `lightseek-lab record-bench`: what the recorder costs at the stack's rates, measured in one
//! loopback run so the with/without comparison shares the machine's state: `--rounds` rounds
//! of two phases, without a recorder (A) and with `lightseek record` running as on the robot
//! (B: its own process at nice +10 as the robot's unit runs it, live view on), in the order AB, BA, AB, ... so a drift of the
//! machine's other load does not fall on one side. Reports, per B phase and as the median,
//! the recorder's CPU (share of one core) and RSS and the file's growth per minute; and the
//! daemon's tick jitter and sensor-to-wheel latency per phase and pooled over all A and all B.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{ServiceNames, TopicSubscriber, WheelCommand, WheelState, create_node};
use lightseek_lab_stack::stack::{Stack, StackConfig};
use lightseek_tb3::MotorKind;
use rustix::process::{Pid, Signal, kill_process};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Seconds per phase.
    #[arg(long, default_value_t = 30.0)]
    phase_s: f64,
    /// Rounds of one phase without and one with the recorder (AB, BA, AB, ...).
    #[arg(long, default_value_t = 3)]
    rounds: u32,
    /// Working directory (logs, the recordings).
    #[arg(long, default_value = "out/record-bench")]
    out: PathBuf,
}

/// Daemon timing over one phase.
#[derive(Debug, Default, Clone)]
struct Timing {
    ticks: usize,
    /// |tick interval - period| [us].
    jitter_us: Vec<f64>,
    /// t_cmd_written - t_sample of applied commands [us].
    e2e_us: Vec<f64>,
}

impl Timing {
    fn extend(&mut self, other: &Timing) {
        self.ticks += other.ticks;
        self.jitter_us.extend_from_slice(&other.jitter_us);
        self.e2e_us.extend_from_slice(&other.e2e_us);
    }

    fn row(&self, label: &str) -> String {
        let j = quantiles(self.jitter_us.clone());
        let e = quantiles(self.e2e_us.clone());
        format!(
            "  {label:<26} {:>6}   {:>6.0} {:>6.0} {:>7.0}       {:>6.0} {:>6.0} {:>7.0}",
            self.ticks, j[0], j[1], j[2], e[0], e[1], e[2]
        )
    }
}

fn quantiles(mut v: Vec<f64>) -> [f64; 3] {
    if v.is_empty() {
        return [f64::NAN; 3];
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    [q(0.5), q(0.99), v[v.len() - 1]]
}

fn measure(
    cmd: &TopicSubscriber<WheelCommand>,
    state: &TopicSubscriber<WheelState>,
    period_ns: u64,
    d: Duration,
) -> Result<Timing> {
    let end = Instant::now() + d;
    let mut ticks: Vec<u64> = Vec::new();
    let mut sample_of: std::collections::HashMap<u64, u64> = std::collections::HashMap::new();
    let mut e2e = Vec::new();
    while Instant::now() < end {
        std::thread::sleep(Duration::from_millis(5));
        while let Some(c) = cmd.receive()? {
            // Every tick's command (the stop command on the way out is flagged STOPPED).
            if !c.flags.contains(lightseek_bus::CommandFlags::STOPPED) {
                ticks.push(c.t_tick_ns);
            }
            // A tick handed a new sample names it: its sensor-to-wheel latency.
            if c.t_sample_ns != 0 {
                sample_of.insert(c.seq, c.t_sample_ns);
            }
        }
        while let Some(w) = state.receive()? {
            if let Some(t) = sample_of.remove(&w.cmd_seq_applied)
                && w.t_cmd_written_ns > t
            {
                e2e.push((w.t_cmd_written_ns - t) as f64 * 1e-3);
            }
        }
    }
    let jitter_us =
        ticks.windows(2).map(|w| (w[1].saturating_sub(w[0]) as f64 - period_ns as f64).abs() * 1e-3).collect();
    Ok(Timing { ticks: ticks.len(), jitter_us, e2e_us: e2e })
}

/// utime + stime [s] and VmRSS, VmHWM [KiB] of `pid`.
fn usage(pid: u32) -> Option<(f64, u64, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    let hz = rustix::param::clock_ticks_per_second().max(1) as f64;
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kib = |key: &str| {
        status
            .lines()
            .find(|l| l.starts_with(key))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
    };
    Some((ticks as f64 / hz, kib("VmRSS:")?, kib("VmHWM:")?))
}

fn dir_bytes(dir: &Path) -> u64 {
    lightseek_record::files::recordings(dir).iter().map(|(_, n)| n).sum()
}

/// The recorder's niceness over the stack's (deploy/systemd/lightseek-record.service).
const RECORDER_NICE: i32 = 10;

/// One B phase's recorder figures.
#[derive(Debug, Clone, Copy)]
struct Cost {
    cpu_pct: f64,
    rss_mb: f64,
    hwm_mb: f64,
    mb_per_min: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Phase B: starts a recorder into `rec_dir`, measures for `phase` after a 2 s start-up
/// (outside the timing window), stops it.
fn with_recorder(
    bin_dir: &Path,
    prefix: &str,
    rec_dir: &Path,
    log: &Path,
    mut measure_phase: impl FnMut() -> Result<Timing>,
) -> Result<(Timing, Cost)> {
    use std::os::unix::process::CommandExt;
    std::fs::remove_dir_all(rec_dir).ok();
    let mut command = std::process::Command::new(bin_dir.join("lightseek"));
    command
        .args(["record", "--prefix", prefix, "--live-port", "0", "--daemon-config", "/nonexistent"])
        .arg("--dir")
        .arg(rec_dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(log)?);
    // SAFETY: the hook runs in the forked child before exec and makes one raw syscall
    // (rustix's nice: no allocation, no lock), which is async-signal-safe. Nice 10 over the
    // stack, as lightseek-record.service's `Nice=10` on the robot; a refusal leaves it at 0.
    unsafe {
        command.pre_exec(|| {
            rustix::process::nice(RECORDER_NICE).ok();
            Ok(())
        });
    }
    let mut recorder = command.spawn().context("starting lightseek record")?;
    std::thread::sleep(Duration::from_secs(2));
    let (cpu0, _, _) = usage(recorder.id()).context("reading the recorder's /proc")?;
    let (bytes0, t0) = (dir_bytes(rec_dir), Instant::now());
    let timing = measure_phase()?;
    let (cpu1, rss_kib, hwm_kib) = usage(recorder.id()).context("reading the recorder's /proc")?;
    let (bytes1, wall_s) = (dir_bytes(rec_dir), t0.elapsed().as_secs_f64());
    // Fails only if it already exited, which the wait below reports.
    kill_process(Pid::from_child(&recorder), Signal::TERM).ok();
    let status = recorder.wait()?;
    if !status.success() {
        bail!("lightseek record exited with {status} (log: {})", log.display());
    }
    let cost = Cost {
        cpu_pct: 100.0 * (cpu1 - cpu0) / wall_s,
        rss_mb: rss_kib as f64 / 1024.0,
        hwm_mb: hwm_kib as f64 / 1024.0,
        mb_per_min: (bytes1.saturating_sub(bytes0)) as f64 / 1e6 * 60.0 / wall_s,
    };
    Ok((timing, cost))
}

pub(crate) fn run(args: &Args) -> Result<()> {
    if !(args.phase_s.is_finite() && args.phase_s >= 5.0) {
        bail!("--phase-s must be >= 5, got {}", args.phase_s);
    }
    if args.rounds == 0 {
        bail!("--rounds must be >= 1");
    }
    let bin_dir = std::env::current_exe()?.parent().context("no directory for the lightseek binary")?.to_path_buf();
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let rec_dir = args.out.join("recording");
    let names = ServiceNames::unique("lightseek-record-bench")?;
    let cfg = StackConfig {
        bin_dir: bin_dir.clone(),
        run_dir: args.out.join("logs"),
        prefix: names.prefix().to_owned(),
        motor: MotorKind::Opencr,
        preset: "tb3".into(),
        design: None,
        seed: Some(1),
        start_heading_rad: None,
        faults: None,
        log_level: "warn".into(),
        timing: false,
    };
    let node = create_node("lightseek-record-bench", SignalHandlingMode::Disabled)?;
    let cmd = TopicSubscriber::open_with_buffer(&node, names.wheel_cmd(), 64)?;
    let state = TopicSubscriber::open_with_buffer(&node, names.wheel_state(), 64)?;
    let period_ns = 10_000_000; // lightseekd's default 100 Hz
    let mut stack = Stack::start(cfg)?;
    let phase = Duration::from_secs_f64(args.phase_s);
    println!(
        "lightseek-lab record-bench: tb3 loopback, {} rounds of {:.0} s without (A) and {:.0} s with (B) the recorder, \
         in the order AB, BA, AB, ...",
        args.rounds, args.phase_s, args.phase_s
    );
    std::thread::sleep(Duration::from_secs(3)); // start-up
    let (mut pooled_a, mut pooled_b) = (Timing::default(), Timing::default());
    let mut rows = Vec::new();
    let mut costs = Vec::new();
    for round in 0..args.rounds {
        let b_first = round % 2 == 1;
        let mut a = None;
        let mut b = None;
        for is_b in [b_first, !b_first] {
            if is_b {
                let log = args.out.join(format!("record-{}.log", round + 1));
                let (t, c) = with_recorder(&bin_dir, names.prefix(), &rec_dir, &log, || {
                    measure(&cmd, &state, period_ns, phase)
                })?;
                costs.push(c);
                b = Some(t);
            } else {
                // Let a just-stopped recorder's exit settle outside the window, like B's start-up.
                std::thread::sleep(Duration::from_secs(2));
                a = Some(measure(&cmd, &state, period_ns, phase)?);
            }
        }
        let (a, b) = (a.context("phase A")?, b.context("phase B")?);
        pooled_a.extend(&a);
        pooled_b.extend(&b);
        let order = if b_first { "BA" } else { "AB" };
        rows.push(a.row(&format!("{} A ({order})", round + 1)));
        rows.push(b.row(&format!("{} B ({order})", round + 1)));
    }
    stack.stop();
    println!("recorder (own process, nice +10, live view on), per B phase:");
    for (i, c) in costs.iter().enumerate() {
        println!(
            "  round {}: CPU {:.2} % of one core, RSS {:.1} MB (peak {:.1} MB), file growth {:.2} MB/min",
            i + 1,
            c.cpu_pct,
            c.rss_mb,
            c.hwm_mb,
            c.mb_per_min
        );
    }
    println!(
        "  median: CPU {:.2} % of one core (target <= 2 %), RSS peak {:.1} MB (target <= 15 MB), {:.2} MB/min",
        median(costs.iter().map(|c| c.cpu_pct).collect()),
        median(costs.iter().map(|c| c.hwm_mb).collect()),
        median(costs.iter().map(|c| c.mb_per_min).collect())
    );
    println!("daemon                        ticks   jitter p50/p99/max [us]    e2e p50/p99/max [us]");
    for r in &rows {
        println!("{r}");
    }
    println!("{}", pooled_a.row("all A (without)"));
    println!("{}", pooled_b.row("all B (with)"));
    Ok(())
}
