//! `lightseek demo`: the whole stack against the simulated TB3, one mission, one report.

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek::stack::{Proc, Stack, StackConfig};
use lightseek::truth::{self, TruthRow};
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{EscTelemetry, Health, ProcessKind, ServiceNames, TopicSubscriber, create_node};
use lightseek_core::Design;
use lightseek_runtime::Shutdown;
use lightseek_sim::TraceRow;
use lightseek_sim::plot::{self, Series};
use lightseek_tb3::MotorKind;
use serde::Serialize;

#[derive(clap::Args)]
pub struct Args {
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
}

/// Per-process facts for the summary.
#[derive(Debug, Clone, Default, Serialize)]
struct ProcessReport {
    last_state: u32,
    last_fault: u32,
    faults_seen: Vec<u32>,
    counters: std::collections::BTreeMap<String, u64>,
    exit_code: Option<i32>,
}

#[derive(Debug, Serialize)]
struct DemoSummary {
    preset: String,
    design: String,
    motor: &'static str,
    #[serde(flatten)]
    judgement: truth::RunJudgement,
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

pub fn run(args: &Args) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!("--duration must be > 0 s, got {}", args.duration);
    }
    let shutdown = Shutdown::install()?;
    let bin_dir = std::env::current_exe()?.parent().context("no directory for the lightseek binary")?.to_path_buf();
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let run_dir = args.out.join("logs");
    std::fs::remove_dir_all(&run_dir).ok(); // the previous run's logs, if any
    let names = ServiceNames::unique("lightseek-demo")?;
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
        "lightseek demo: {} ({}), motor {}, {:.0} s; logs in {}",
        args.preset,
        args.design.map_or("preset design".to_owned(), |d| d.to_string()),
        args.motor.name(),
        args.duration,
        cfg.run_dir.display()
    );
    let mut stack = Stack::start(cfg.clone())?;
    let start = Instant::now();
    let mut telemetry: Vec<EscTelemetry> = Vec::new();
    let mut reports: Vec<ProcessReport> = vec![ProcessReport::default(); 4];
    let mut crashed = None;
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
        if let Some((p, status)) = stack.exited().into_iter().next() {
            crashed = Some((p, status));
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
    let statuses = stack.stop();
    drop(stack);
    for (p, status) in statuses {
        let i = health_subs.iter().position(|(k, _)| *k == kind(p)).unwrap_or(0);
        reports[i].exit_code = status.and_then(|s| s.code());
    }
    if let Some((p, status)) = crashed {
        bail!("{} exited unexpectedly ({status}); the stack was stopped. See {}", p.binary(), cfg.log(p).display());
    }

    let rows = truth::read(&cfg.truth_csv()).with_context(|| format!("reading {}", cfg.truth_csv().display()))?;
    if rows.is_empty() {
        bail!("the world recorded no ground truth; see {}", cfg.log(Proc::Sim).display());
    }
    let judgement = truth::judge(&rows, args.radius);
    let overruns = telemetry.last().map_or(0, |t| t.overruns);
    let trace = merge(&rows, &telemetry);
    write_trace(&args.out.join("trace.csv"), &rows, &trace)?;
    let series = [Series {
        label: format!("{} (processes)", args.design.map_or("gekf".into(), |d| d.to_string())),
        trace: &lightseek_sim::Trace { rows: trace },
    }];
    plot::write_all(&args.out, &series, 1.1)?;
    let summary = DemoSummary {
        preset: args.preset.clone(),
        design: args.design.map_or("preset".into(), |d| d.to_string()),
        motor: args.motor.name(),
        judgement,
        overruns,
        processes: health_subs.iter().map(|(k, _)| proc_name(*k)).zip(reports).collect(),
    };
    std::fs::write(args.out.join("summary.json"), serde_json::to_string_pretty(&summary)? + "\n")?;
    let j = &summary.judgement;
    println!(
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
    );
    println!("report: {}/{{trace.csv,summary.json,*.png}}", args.out.display());
    Ok(())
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
            while i + 1 < telemetry.len() && telemetry[i + 1].t_ns <= r.mono_ns {
                i += 1;
            }
            let mut row = truth::to_trace_row(r);
            if let Some(t) = telemetry.get(i).filter(|t| t.t_ns <= r.mono_ns) {
                row.a_x = t.a_x;
                row.a_y = t.a_y;
                row.grad_x = t.grad_x;
                row.grad_y = t.grad_y;
                row.j_x = t.j_x;
                row.j_y = t.j_y;
                row.f_meas = t.f;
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
