//! `lightseek-lab demo`: the whole stack against the simulated TB3, one mission, one report.
//!
//! The report (trace.csv, summary.json, figures) is written whatever ends the run: the
//! mission's end, Ctrl-C, or a failed process. A process has failed when it exits, or when its
//! health stops for [`HEALTH_SILENCE_NS`] (a hang); the demo
//! then stops the stack, names the process and how it failed (exit code, signal, hang) in the
//! summary and on stderr, and exits non-zero.

use std::io::{Read, Seek, SeekFrom, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{EscTelemetry, Health, ProcessKind, ServiceNames, TopicSubscriber, create_node};
use lightseek_core::Design;
use lightseek_lab_stack::stack::{Proc, Scheduling, Stack, StackConfig, StackOptions};
use lightseek_lab_stack::truth::{self, TruthRow};
use lightseek_runtime::Shutdown;
use lightseek_runtime::clock::monotonic_ns;
use lightseek_sim::TraceRow;
use lightseek_sim::plot::{self, Series};
use lightseek_tb3::MotorKind;
use serde::Serialize;

use lightseek_bus::payload::HEALTH_SILENCE_NS;

/// A process that has sent no health this long after the stack started has failed (debug
/// builds on a loaded machine take a few seconds to come up).
const STARTUP_GRACE_NS: u64 = 10_000_000_000;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Mission length in seconds (real time).
    #[arg(long, default_value_t = 90.0)]
    duration: f64,
    /// Output directory: trace.csv, summary.json, figures, logs/.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    /// Preset for the world and the controller (a TB3 preset).
    #[arg(long, default_value = "tb3")]
    preset: String,
    /// Controller design; default: the preset's.
    #[arg(long)]
    design: Option<Design>,
    /// Motor device the simulated robot exposes: opencr or xl430.
    #[arg(long, default_value_t = MotorKind::Opencr)]
    motor: MotorKind,
    /// Sensor noise seed.
    #[arg(long)]
    seed: Option<u64>,
    /// True start heading of the robot [rad].
    #[arg(long, allow_hyphen_values = true)]
    heading: Option<f64>,
    /// Settling radius for the summary [m].
    #[arg(long, default_value_t = 0.10)]
    radius: f64,
    /// Bus prefix of the stack (docs/bus.md); default: `lightseek-demo-<pid>-0`, so a demo
    /// never meets the robot's services or another demo. Printed at start.
    #[arg(long)]
    prefix: Option<String>,
    /// What sends the light lines: `fake` (default), or a shipped sketch on the emulated board,
    /// `firmware-bh1750` / `firmware-photodiode` (scripts/build-firmware.sh builds them).
    #[arg(long, default_value = "fake", value_parser = parse_sensor)]
    sensor: String,
    /// The stack's scheduler: `normal` (a laptop's), or `fifo`, as the robot's units run it
    /// (SCHED_FIFO at their priorities; needs root or an RLIMIT_RTPRIO, else it runs normal
    /// and says so), so normal-priority load cannot preempt it (serial input still passes a
    /// normal-priority kernel worker: docs/reliability.md).
    #[arg(long, value_enum, default_value_t = Scheduling::Normal)]
    sched: Scheduling,
    /// Recording and live view (cli/src/record_demo.rs).
    #[command(flatten)]
    record: crate::record_demo::DemoRecordArgs,
}

/// A `--sensor` name tb3-sim knows, refused here with the list rather than by tb3-sim later.
fn parse_sensor(name: &str) -> Result<String, String> {
    match lightseek_tb3_sim::config::SensorSource::parse(name) {
        Some(_) => Ok(name.to_owned()),
        None => {
            let names: Vec<&str> = lightseek_tb3_sim::config::SensorSource::ALL.iter().map(|(_, n)| *n).collect();
            Err(format!("unknown sensor {name:?}: one of {}", names.join(", ")))
        }
    }
}

/// Per-process facts for the summary.
#[derive(Debug, Clone, Default, Serialize)]
struct ProcessReport {
    last_state: u32,
    last_fault: u32,
    faults_seen: Vec<u32>,
    counters: std::collections::BTreeMap<String, u64>,
    exit_code: Option<i32>,
    /// Signal that ended it (SIGKILL after a hang or after the stop's grace period too).
    exit_signal: Option<i32>,
}

/// Which process failed, when and how.
#[derive(Debug, Clone, Serialize)]
struct Failure {
    process: &'static str,
    /// Seconds since the stack started.
    t_s: f64,
    /// `exit`, `signal` or `hang`.
    kind: &'static str,
    exit_code: Option<i32>,
    signal: Option<i32>,
    /// One line for people: "exited with code 3", "killed by signal 9 (SIGKILL)", "hung: no
    /// health for 2.4 s".
    how: String,
}

/// What ended the run.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum Ending {
    /// The mission ran its duration.
    Completed,
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// A process failed ([`Failure`]).
    Failed,
}

#[derive(Debug, Serialize)]
struct DemoSummary {
    preset: String,
    design: String,
    motor: &'static str,
    prefix: String,
    /// `fifo` when the stack ran under SCHED_FIFO (`--sched fifo`, granted), else `normal`.
    scheduler: &'static str,
    ended: Ending,
    failure: Option<Failure>,
    #[serde(flatten)]
    judgement: Option<truth::RunJudgement>,
    /// Whether and when the controller reported it found the source (`SOURCE_FOUND`).
    found: crate::found::FoundSummary,
    overruns: u64,
    processes: Vec<(&'static str, ProcessReport)>,
}

/// The last complete row of a growing CSV, read from its end.
fn last_row(path: &Path) -> Option<TruthRow> {
    let mut f = std::fs::File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    let mut header = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(&mut f), &mut header).ok()?;
    f.seek(SeekFrom::Start(len.saturating_sub(2048))).ok()?;
    let mut tail = String::new();
    f.read_to_string(&mut tail).ok()?;
    // The final line may still be half written: the one before it is complete.
    let last = tail.lines().rev().nth(1)?;
    truth::parse(&format!("{header}{last}\n"), "truth tail").ok()?.pop()
}

pub(crate) fn run(args: &Args) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!("--duration must be > 0 s, got {}", args.duration);
    }
    let shutdown = Shutdown::install()?;
    let bin_dir = std::env::current_exe()?.parent().context("no directory for the lightseek binary")?.to_path_buf();
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let run_dir = args.out.join("logs");
    std::fs::remove_dir_all(&run_dir).ok(); // the previous run's logs, if any
    let names = match &args.prefix {
        Some(p) => ServiceNames::new(p).with_context(|| format!("--prefix {p:?}"))?,
        None => ServiceNames::unique("lightseek-demo")?,
    };
    let cfg = StackConfig {
        bin_dir,
        run_dir,
        prefix: names.prefix().to_owned(),
        motor: args.motor,
        preset: args.preset.clone(),
        design: args.design,
        seed: args.seed,
        start_heading_rad: args.heading,
        faults: None,
        log_level: "info".to_owned(),
        timing: false,
    };
    let node = create_node("lightseek-demo", SignalHandlingMode::Disabled)?;
    let telemetry_sub = TopicSubscriber::open(&node, names.telemetry())?;
    let health_subs: Vec<(ProcessKind, TopicSubscriber<Health>)> =
        [ProcessKind::SensorDriver, ProcessKind::Daemon, ProcessKind::MotorBridge, ProcessKind::Sim]
            .into_iter()
            .map(|k| TopicSubscriber::open(&node, names.health(k)).map(|s| (k, s)))
            .collect::<Result<_, _>>()?;

    println!(
        "lightseek-lab demo: {} ({}), motor {}, {:.0} s; bus prefix {}; logs in {}",
        args.preset,
        args.design.map_or("preset design".to_owned(), |d| d.to_string()),
        args.motor.name(),
        args.duration,
        cfg.prefix,
        cfg.run_dir.display()
    );
    println!("  watch it: lightseek status --prefix {} --watch", cfg.prefix);
    let recorder = crate::record_demo::start(
        &args.record,
        &names,
        &args.out,
        crate::record_demo::daemon_toml(&args.preset, args.design),
    )?;
    if args.sensor != "fake" {
        // tb3-sim reads its sensor source from the config file the stack hands it.
        std::fs::create_dir_all(&cfg.run_dir)?;
        std::fs::write(cfg.sim_config(), format!("sensor = \"{}\"\n", args.sensor))
            .with_context(|| format!("writing {}", cfg.sim_config().display()))?;
    }
    let scheduling = args.sched;
    let mut stack = Stack::start_with(cfg.clone(), StackOptions { scheduling, ..StackOptions::default() })?;
    if let Some(e) = stack.fifo_refused() {
        eprintln!("lightseek-lab demo: SCHED_FIFO refused ({e}); the stack runs under the normal scheduler");
    }
    let scheduler =
        if scheduling == Scheduling::AsDeployed && stack.fifo_refused().is_none() { "fifo" } else { "normal" };
    let start = Instant::now();
    let start_ns = monotonic_ns();
    let mut telemetry: Vec<EscTelemetry> = Vec::new();
    let mut reports: Vec<ProcessReport> = vec![ProcessReport::default(); 4];
    // Publisher stamp of each process' latest health message.
    let mut last_health_ns: Vec<Option<u64>> = vec![None; 4];
    let mut failure = None;
    let mut last_print = Instant::now();
    // On a terminal the progress line redraws in place; in a log, one line every 5 s.
    let tty = std::io::IsTerminal::is_terminal(&std::io::stdout());
    let print_every = if tty { Duration::from_millis(500) } else { Duration::from_secs(5) };
    while start.elapsed().as_secs_f64() < args.duration && !shutdown.requested() {
        std::thread::sleep(Duration::from_millis(100));
        while let Some(t) = telemetry_sub.receive()? {
            telemetry.push(t);
        }
        for (i, (_, sub)) in health_subs.iter().enumerate() {
            while let Some(h) = sub.receive()? {
                last_health_ns[i] = Some(h.t_ns);
                let r = &mut reports[i];
                r.last_state = h.state;
                r.last_fault = h.fault;
                if h.fault != 0 && !r.faults_seen.contains(&h.fault) {
                    r.faults_seen.push(h.fault);
                }
                let names = lightseek_bus::payload::counters::names(
                    ProcessKind::from_code(h.process).unwrap_or(ProcessKind::Sim),
                );
                r.counters = names.iter().zip(h.counters).map(|(n, v)| ((*n).to_owned(), v)).collect();
            }
        }
        let t_s = start.elapsed().as_secs_f64();
        if let Some((p, status)) = stack.exited().into_iter().next() {
            failure = Some(exit_failure(p, status, t_s));
            break;
        }
        if let Some(f) = hang(&health_subs, &last_health_ns, start_ns, t_s) {
            failure = Some(f);
            break;
        }
        if last_print.elapsed() >= print_every {
            last_print = Instant::now();
            let a = telemetry.last().map_or([0.0; 2], |t| [t.a_x, t.a_y]);
            let d = last_row(&cfg.truth_csv()).map(|r| r.distance());
            print!(
                "{}  t = {:5.1} s   distance to lamp {}   a = ({:.3}, {:.3})   {}",
                if tty { "\r" } else { "" },
                start.elapsed().as_secs_f64(),
                d.map_or("   -   ".to_owned(), |d| format!("{d:5.2} m")),
                a[0],
                a[1],
                if tty { "" } else { "\n" }
            );
            std::io::stdout().flush()?;
        }
    }
    println!();
    let ended = match (&failure, shutdown.requested()) {
        (Some(_), _) => Ending::Failed,
        (None, true) => Ending::Interrupted,
        (None, false) => Ending::Completed,
    };
    if let Some(f) = &failure {
        eprintln!("lightseek-lab demo: {} failed at t = {:.1} s: {}; stopping the stack", f.process, f.t_s, f.how);
        // A hung process may ignore SIGTERM (stopped, or stuck): SIGKILL it first.
        if f.kind == "hang"
            && let Some(p) = Proc::ALL.into_iter().find(|p| p.binary() == f.process)
        {
            stack.kill(p, libc::SIGKILL);
        }
    }
    let statuses = stack.stop();
    drop(stack);
    if let Some(r) = recorder {
        r.finish()?;
    }
    for (p, status) in statuses {
        let i = health_subs.iter().position(|(k, _)| *k == kind(p)).unwrap_or(0);
        reports[i].exit_code = status.and_then(|s| s.code());
        reports[i].exit_signal = status.and_then(|s| s.signal());
    }
    if let Some(f) = &failure
        && let Some(i) = health_subs.iter().position(|(k, _)| proc_name(*k) == f.process)
    {
        reports[i].exit_code = reports[i].exit_code.or(f.exit_code);
        reports[i].exit_signal = reports[i].exit_signal.or(f.signal);
    }

    // The report, whatever ended the run.
    let rows = truth::read(&cfg.truth_csv()).unwrap_or_default();
    let judgement = (!rows.is_empty()).then(|| truth::judge(&rows, args.radius));
    let overruns = telemetry.last().map_or(0, |t| t.overruns);
    let trace = merge(&rows, &telemetry);
    write_trace(&args.out.join("trace.csv"), &rows, &trace)?;
    if !rows.is_empty() {
        let series = [Series {
            label: format!("{} (processes)", args.design.map_or("gekf".into(), |d| d.to_string())),
            trace: &lightseek_sim::Trace { rows: trace },
        }];
        plot::write_all(&args.out, &series, 1.1)?;
    }
    let summary = DemoSummary {
        preset: args.preset.clone(),
        design: args.design.map_or("preset".into(), |d| d.to_string()),
        motor: args.motor.name(),
        prefix: cfg.prefix.clone(),
        scheduler,
        ended,
        failure: failure.clone(),
        judgement,
        found: crate::found::summarize(&telemetry, &rows),
        overruns,
        processes: health_subs.iter().map(|(k, _)| proc_name(*k)).zip(reports).collect(),
    };
    std::fs::write(args.out.join("summary.json"), serde_json::to_string_pretty(&summary)? + "\n")?;
    match &summary.judgement {
        Some(j) => println!(
            "{}: final distance {:.3} m (closest {:.3} m); {}; residual p-p {:.3}/{:.3} m; {} daemon overruns",
            if j.converge_time_s.is_some() { "found the lamp" } else { "did not settle at the lamp" },
            j.final_distance_m,
            j.min_distance_m,
            j.converge_time_s.map_or(format!("never stayed within {:.2} m", j.converge_radius_m), |t| format!(
                "within {:.2} m from t = {t:.1} s",
                j.converge_radius_m
            )),
            j.residual_ptp_m[0],
            j.residual_ptp_m[1],
            overruns
        ),
        None => println!("the world recorded no ground truth; see {}", cfg.log(Proc::Sim).display()),
    }
    println!("report: {}/{{trace.csv,summary.json,*.png}}", args.out.display());
    if let Some(f) = failure {
        let log = Proc::ALL.into_iter().find(|p| p.binary() == f.process).map(|p| cfg.log(p));
        bail!(
            "{} failed at t = {:.1} s ({}); the stack was stopped. See {}",
            f.process,
            f.t_s,
            f.how,
            log.map_or_else(|| cfg.run_dir.display().to_string(), |l| l.display().to_string())
        );
    }
    Ok(())
}

/// The failure of a process that exited by itself during the mission.
fn exit_failure(p: Proc, status: std::process::ExitStatus, t_s: f64) -> Failure {
    let (kind, how) = match (status.code(), status.signal()) {
        (Some(c), _) => ("exit", format!("exited with code {c}")),
        (None, Some(s)) => ("signal", format!("killed by signal {s} ({})", signal_name(s))),
        (None, None) => ("exit", format!("ended ({status})")),
    };
    Failure { process: p.binary(), t_s, kind, exit_code: status.code(), signal: status.signal(), how }
}

/// The first process whose health has been silent for [`HEALTH_SILENCE_NS`] (judged by the
/// publisher's own stamps, so a late wake-up of the demo itself is no hang), or that sent none
/// within [`STARTUP_GRACE_NS`] of the start.
fn hang(
    subs: &[(ProcessKind, TopicSubscriber<Health>)],
    last_ns: &[Option<u64>],
    start_ns: u64,
    t_s: f64,
) -> Option<Failure> {
    let now = monotonic_ns();
    subs.iter().zip(last_ns).find_map(|((k, _), last)| {
        let silent_ns = match last {
            Some(t) => now.saturating_sub(*t).checked_sub(HEALTH_SILENCE_NS).map(|_| now.saturating_sub(*t)),
            None => now.saturating_sub(start_ns).checked_sub(STARTUP_GRACE_NS).map(|_| now.saturating_sub(start_ns)),
        }?;
        let how = match last {
            Some(_) => format!("hung: no health for {:.1} s", silent_ns as f64 * 1e-9),
            None => format!("hung: no health within {:.1} s of the start", silent_ns as f64 * 1e-9),
        };
        Some(Failure { process: proc_name(*k), t_s, kind: "hang", exit_code: None, signal: None, how })
    })
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGINT => "SIGINT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGILL => "SIGILL",
        libc::SIGFPE => "SIGFPE",
        _ => "signal",
    }
}

fn kind(p: Proc) -> ProcessKind {
    match p {
        Proc::Sim => ProcessKind::Sim,
        Proc::MotorBridge => ProcessKind::MotorBridge,
        Proc::SensorDriver => ProcessKind::SensorDriver,
        Proc::Daemon => ProcessKind::Daemon,
    }
}

fn proc_name(k: ProcessKind) -> &'static str {
    match k {
        ProcessKind::SensorDriver => "sensor-driver",
        ProcessKind::Daemon => "lightseekd",
        ProcessKind::MotorBridge => "motor-bridge",
        ProcessKind::Sim => "tb3-sim",
    }
}

/// Ground truth with the daemon's telemetry (amplitudes, gradient estimate, J) of the latest
/// tick at or before each row.
fn merge(rows: &[TruthRow], telemetry: &[EscTelemetry]) -> Vec<TraceRow> {
    let mut i = 0;
    rows.iter()
        .map(|r| {
            let mut row = truth::to_trace_row(r);
            if let Some(t) = truth::telemetry_at(telemetry, &mut i, r.mono_ns) {
                truth::with_estimator(&mut row, t);
            }
            row
        })
        .collect()
}

fn write_trace(path: &Path, rows: &[TruthRow], trace: &[TraceRow]) -> Result<()> {
    let mut w =
        std::io::BufWriter::new(std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?);
    writeln!(w, "{},a_x,a_y,grad_x,grad_y,j_x,j_y", truth::COLUMNS[..10].join(","))?;
    for (r, t) in rows.iter().zip(trace) {
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t,
            r.mono_ns,
            r.x,
            r.y,
            r.theta,
            r.src_x,
            r.src_y,
            r.light,
            r.cmd_v,
            r.cmd_w,
            t.a_x,
            t.a_y,
            t.grad_x,
            t.grad_y,
            t.j_x,
            t.j_y
        )?;
    }
    w.flush()?;
    Ok(())
}
