//! `lightseek-lab fleet-bench`: the fleet link's footprint (issue 26 item 7). It runs N
//! fleet-link processes on this machine, each on its own bus prefix and TCP port (a full
//! mesh of explicit endpoints on localhost), feeds each a stand-in daemon's `estimate` at
//! 100 Hz (the tb3 preset's tick), and measures each link's CPU share, peak RSS and the TCP
//! payload bytes it sends (the kernel's `tcp_info`, through `ss`), and what reaches every robot's `fleet_peer`. With
//! the stack's binaries beside it, it also runs one whole robot (the four processes) whose
//! bus one of the links serves, once with the fleet and once alone, and reports the daemon's
//! overruns in both.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::{
    EscTelemetry, EstimateFlags, FleetPeer, GradientEstimate, Ipc, ServiceNames, TopicPublisher, TopicSubscriber,
    create_node,
};
use lightseek_lab_stack::stack::{Scheduling, Stack, StackConfig, StackOptions};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_tb3::MotorKind;

use crate::bench::footprint::{clock_ticks_per_s, cpu_ticks, peak_rss_kib, read_proc};

/// Arguments of `fleet-bench`.
#[derive(clap::Args)]
pub(crate) struct Args {
    /// Fleet sizes to measure.
    #[arg(long, value_delimiter = ',', default_value = "3,10")]
    robots: Vec<u16>,
    /// Measured seconds per fleet size (after the warm-up).
    #[arg(long, default_value_t = 30.0)]
    secs: f64,
    /// Seconds before measuring: the links connect and the tables fill.
    #[arg(long, default_value_t = 5.0)]
    warmup_s: f64,
    /// Directory of fleet-link (and the stack's binaries); default: next to this binary.
    #[arg(long, value_name = "DIR")]
    bin_dir: Option<PathBuf>,
    /// Skip the whole-robot run (the daemon's overruns with and without the fleet).
    #[arg(long)]
    no_stack: bool,
    /// Run everything under the normal scheduler at nice 0. By default it runs as deployed:
    /// the stack's processes SCHED_FIFO at their units' priorities where the OS permits, the
    /// links at the unit's `Nice=10`.
    #[arg(long)]
    normal: bool,
}

/// The stand-in daemons' estimate rate: the tb3 preset's 100 Hz tick.
const ESTIMATE_PERIOD_NS: u64 = 10_000_000;

struct Robot {
    names: ServiceNames,
    estimate: Option<TopicPublisher<GradientEstimate>>,
    peers: TopicSubscriber<FleetPeer>,
    received: u64,
    child: std::process::Child,
    pid: u32,
}

impl Drop for Robot {
    fn drop(&mut self) {
        let _killed = self.child.kill();
        let _reaped = self.child.wait();
    }
}

fn free_port() -> Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// One link's figures over the measured window.
#[derive(Debug, Clone, Copy)]
struct LinkFigures {
    cpu_percent: f64,
    peak_rss_mb: f64,
    write_bytes_per_s: f64,
    peers_per_s: f64,
}

/// TCP payload bytes sent so far by every established socket of each process, from the
/// kernel's `tcp_info` (`ss -tinp`: `bytes_sent`, headers not counted), by pid.
fn tcp_bytes_sent() -> std::collections::BTreeMap<u32, u64> {
    let mut out = std::collections::BTreeMap::new();
    let Ok(o) = std::process::Command::new("ss").args(["-tinpH", "state", "established"]).output() else { return out };
    let text = String::from_utf8_lossy(&o.stdout);
    let mut owner: Option<u32> = None;
    for line in text.lines() {
        if let Some(at) = line.find("pid=") {
            owner = line[at + 4..].split(|c: char| !c.is_ascii_digit()).next().and_then(|p| p.parse().ok());
        }
        if let (Some(pid), Some(at)) = (owner, line.find("bytes_sent:")) {
            let n: u64 =
                line[at + 11..].split(|c: char| !c.is_ascii_digit()).next().and_then(|v| v.parse().ok()).unwrap_or(0);
            *out.entry(pid).or_insert(0) += n;
            owner = None;
        }
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn spawn_link(
    bin: &Path,
    dir: &Path,
    id: u16,
    n: u16,
    prefix: &str,
    port: u16,
    connect: &[u16],
    nice: bool,
) -> Result<std::process::Child> {
    // Starts on a line 0.5 m apart, 3 m from the origin, facing it.
    let y_m = 0.5 * (f64::from(id) - 1.0 - 0.5 * f64::from(n - 1));
    let cfg = dir.join(format!("link-{id}.toml"));
    std::fs::write(
        &cfg,
        format!("log_level = \"warn\"\n[robot]\nid = {id}\nx_m = 3.0\ny_m = {y_m}\nheading_deg = 180.0\n"),
    )?;
    let mut cmd = if nice {
        // The unit's Nice=10.
        let mut c = std::process::Command::new("nice");
        c.args(["-n", "10"]).arg(bin);
        c
    } else {
        std::process::Command::new(bin)
    };
    cmd.arg("--config").arg(&cfg).args(["--prefix", prefix]).arg("--listen").arg(format!("tcp/127.0.0.1:{port}"));
    for c in connect {
        cmd.arg("--connect").arg(format!("tcp/127.0.0.1:{c}"));
    }
    cmd.stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null());
    cmd.spawn().with_context(|| format!("starting {}", bin.display()))
}

fn estimate(now_ns: u64, k: u64) -> GradientEstimate {
    let s = (k as f64 * 0.01).sin();
    GradientEstimate {
        t_ns: now_ns,
        t_sample_ns: now_ns.saturating_sub(3_000_000),
        t0_ns: 1,
        x_m: 0.5 + 0.1 * s,
        y_m: 0.05 * s,
        theta_rad: 0.1 * s,
        value_raw: 120.0 + s,
        f: (120.0 + s).ln(),
        grad_x: 0.4,
        grad_y: 0.05 * s,
        p_xx: 0.02,
        p_xy: 0.001,
        p_yy: 0.03,
        flags: EstimateFlags::VALID,
        ..GradientEstimate::zeroed()
    }
}

/// Runs a fleet of `n` links for warm-up + `secs`; `stack` is the prefix of a whole robot
/// that robot 1's link serves (no stand-in estimate on it). Returns each link's figures.
fn run_fleet(
    bin: &Path,
    dir: &Path,
    node: &Node<Ipc>,
    n: u16,
    args: &Args,
    stack: Option<&ServiceNames>,
) -> Result<Vec<LinkFigures>> {
    let mut robots = Vec::new();
    let mut ports = Vec::new();
    for id in 1..=n {
        let names = match (id, stack) {
            (1, Some(s)) => s.clone(),
            _ => ServiceNames::unique(&format!("fleet-bench-{id}"))?,
        };
        let port = free_port()?;
        let estimate =
            if id == 1 && stack.is_some() { None } else { Some(TopicPublisher::open(node, names.estimate())?) };
        let peers = TopicSubscriber::open_with_buffer(node, names.fleet_peer(), 64)?;
        let child = spawn_link(bin, dir, id, n, names.prefix(), port, &ports, !args.normal)?;
        let pid = child.id();
        ports.push(port);
        robots.push(Robot { names, estimate, peers, received: 0, child, pid });
    }
    let warm_end = Instant::now() + Duration::from_secs_f64(args.warmup_s);
    let mut k = 0u64;
    let mut next = monotonic_ns();
    let mut pump = |robots: &mut Vec<Robot>, until: Instant, count: bool| -> Result<()> {
        while Instant::now() < until {
            let now = monotonic_ns();
            if now >= next {
                k += 1;
                for r in robots.iter() {
                    if let Some(p) = &r.estimate {
                        p.send(estimate(now, k))?;
                    }
                }
                next += ESTIMATE_PERIOD_NS;
            }
            for r in robots.iter_mut() {
                while let Some(_p) = r.peers.receive()? {
                    if count {
                        r.received += 1;
                    }
                }
            }
            for r in robots.iter_mut() {
                if let Some(status) = r.child.try_wait()? {
                    bail!("fleet-link of {} exited ({status})", r.names.prefix());
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(())
    };
    pump(&mut robots, warm_end, false)?;
    let sent0 = tcp_bytes_sent();
    let before: Vec<(Option<u64>, Option<u64>)> = robots
        .iter()
        .map(|r| (read_proc(r.pid, "stat").and_then(|s| cpu_ticks(&s)), sent0.get(&r.pid).copied()))
        .collect();
    let start = Instant::now();
    pump(&mut robots, start + Duration::from_secs_f64(args.secs), true)?;
    let wall_s = start.elapsed().as_secs_f64();
    let tck = clock_ticks_per_s();
    let sent1 = tcp_bytes_sent();
    let mut out = Vec::new();
    for (r, (t0, w0)) in robots.iter().zip(before) {
        let t1 = read_proc(r.pid, "stat").and_then(|s| cpu_ticks(&s));
        let w1 = sent1.get(&r.pid).copied();
        let rss = read_proc(r.pid, "status").and_then(|s| peak_rss_kib(&s));
        out.push(LinkFigures {
            cpu_percent: match (t0, t1) {
                (Some(a), Some(b)) => b.saturating_sub(a) as f64 / tck / wall_s * 100.0,
                _ => f64::NAN,
            },
            peak_rss_mb: rss.map_or(f64::NAN, |k| k as f64 / 1024.0),
            write_bytes_per_s: match (w0, w1) {
                (Some(a), Some(b)) => b.saturating_sub(a) as f64 / wall_s,
                _ => f64::NAN,
            },
            peers_per_s: r.received as f64 / wall_s,
        });
    }
    Ok(out)
}

fn summary(n: u16, figures: &[LinkFigures]) -> String {
    let max = |f: fn(&LinkFigures) -> f64| figures.iter().map(f).fold(f64::NAN, f64::max);
    let mean = |f: fn(&LinkFigures) -> f64| figures.iter().map(f).sum::<f64>() / figures.len().max(1) as f64;
    format!(
        "| {n} | {:.2} / {:.2} | {:.1} / {:.1} | {:.0} / {:.0} | {:.1} (expected {}) |",
        mean(|f| f.cpu_percent),
        max(|f| f.cpu_percent),
        mean(|f| f.peak_rss_mb),
        max(|f| f.peak_rss_mb),
        mean(|f| f.write_bytes_per_s),
        max(|f| f.write_bytes_per_s),
        mean(|f| f.peers_per_s),
        (n - 1) * 10,
    )
}

/// The daemon's overruns over a run of `secs` of a whole robot, with `fleet` links beside it
/// (0: alone).
fn stack_overruns(bin_dir: &Path, dir: &Path, node: &Node<Ipc>, fleet: u16, args: &Args) -> Result<(u64, u64)> {
    let names = ServiceNames::unique("fleet-bench-stack")?;
    let cfg = StackConfig {
        bin_dir: bin_dir.to_path_buf(),
        run_dir: dir.join(format!("stack-{fleet}")),
        prefix: names.prefix().to_owned(),
        motor: MotorKind::Opencr,
        preset: "tb3".to_owned(),
        design: None,
        seed: Some(1),
        start_heading_rad: None,
        faults: None,
        log_level: "warn".to_owned(),
        timing: false,
    };
    let telemetry: TopicSubscriber<EscTelemetry> = TopicSubscriber::open_with_buffer(node, names.telemetry(), 64)?;
    let scheduling = if args.normal { Scheduling::Normal } else { Scheduling::AsDeployed };
    let mut stack = Stack::start_with(cfg, StackOptions { scheduling, ..StackOptions::default() })
        .map_err(|e| anyhow::anyhow!("the stack did not start: {e}"))?;
    if let Some(why) = stack.fifo_refused() {
        println!("(SCHED_FIFO refused: {why}; the stack runs under the normal scheduler)");
    }
    let mut last = None;
    let drain = |last: &mut Option<EscTelemetry>| -> Result<()> {
        while let Some(t) = telemetry.receive()? {
            *last = Some(t);
        }
        Ok(())
    };
    std::thread::sleep(Duration::from_secs(1));
    drain(&mut last)?;
    let first = last.map_or(0, |t| t.overruns);
    let ticks0 = last.map_or(0, |t| t.tick);
    let measured = if fleet > 0 {
        run_fleet(&bin_dir.join("fleet-link"), dir, node, fleet, args, Some(&names)).map(|_| ())
    } else {
        std::thread::sleep(Duration::from_secs_f64(args.warmup_s + args.secs));
        Ok(())
    };
    drain(&mut last)?;
    let exited = stack.exited();
    stack.stop();
    measured?;
    if !exited.is_empty() {
        bail!("{exited:?} exited during the run");
    }
    let t = last.context("no telemetry from the daemon")?;
    Ok((t.overruns.saturating_sub(first), t.tick.saturating_sub(ticks0)))
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let bin_dir = match &args.bin_dir {
        Some(d) => d.clone(),
        None => std::env::current_exe()?.parent().map(Path::to_path_buf).context("no directory of this binary")?,
    };
    let bin = bin_dir.join("fleet-link");
    if !bin.exists() {
        bail!("{} not found (cargo build --release -p fleet-link, or --bin-dir)", bin.display());
    }
    let dir = std::env::temp_dir().join(format!("lightseek-fleet-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let node = create_node("fleet-bench", SignalHandlingMode::Disabled)?;
    println!("fleet-link footprint: {} s per size after {} s of warm-up, {}", args.secs, args.warmup_s, bin.display());
    println!("fleet message: {} bytes of payload at 10 Hz per robot", lightseek_fleet::MESSAGE_LEN);
    println!();
    println!(
        "| robots | CPU % of a core (mean / max link) | peak RSS MB (mean / max) | TCP bytes sent/s (mean / max link) | fleet_peer records/s per robot |"
    );
    println!("|---|---|---|---|---|");
    for &n in &args.robots {
        if n < 2 {
            bail!("--robots: a fleet has at least 2 robots, not {n}");
        }
        let figures = run_fleet(&bin, &dir, &node, n, args, None)?;
        println!("{}", summary(n, &figures));
    }
    if !args.no_stack {
        let needed = ["tb3-sim", "motor-bridge", "sensor-driver", "lightseekd"];
        if let Some(missing) = needed.iter().find(|b| !bin_dir.join(b).exists()) {
            println!("\nwhole robot: skipped ({missing} not in {})", bin_dir.display());
        } else {
            let fleet = args.robots.iter().copied().max().unwrap_or(10);
            let (alone, alone_ticks) = stack_overruns(&bin_dir, &dir, &node, 0, args)?;
            let (with, with_ticks) = stack_overruns(&bin_dir, &dir, &node, fleet, args)?;
            println!(
                "\nwhole robot (tb3, OpenCR, {}), daemon overruns over {:.0} s:",
                if args.normal {
                    "normal scheduler"
                } else {
                    "as deployed: the stack SCHED_FIFO where permitted, the links nice 10"
                },
                args.warmup_s + args.secs
            );
            println!("| run | ticks | overruns |");
            println!("|---|---|---|");
            println!("| alone | {alone_ticks} | {alone} |");
            println!("| its link among {fleet} links | {with_ticks} | {with} |");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
