//! Footprint: the controller tick's CPU cost measured directly, and each stack process' CPU
//! share and peak RSS during a short run against the simulated robot.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Result, anyhow};
use lightseek_bus::ServiceNames;
use lightseek_core::{ControllerParams, Esc, Measurement};
use lightseek_lab_stack::latency_report::{E2e, ProcessFootprint, Processes};
use lightseek_lab_stack::stack::{Proc, Scheduling, Stack, StackConfig, StackOptions};
use lightseek_runtime::Shutdown;
use lightseek_tb3::MotorKind;

use super::e2e::{self, Probe, Records};
use super::os::thread_cpu_ns;

/// Pause between two drains of the bus observer (and checks of the stack).
const POLL: Duration = Duration::from_millis(5);

/// Tick cost: ESC + HPF + adaptation + a GEKF update on every call.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TickCost {
    pub n: u64,
    /// Thread CPU ns per tick.
    pub ns_per_tick: f64,
    /// Wall ns per tick (includes preemption on a shared machine).
    pub wall_ns_per_tick: f64,
}

pub(crate) fn tick_cost(n: u32) -> Result<TickCost> {
    let mut esc = Esc::new(ControllerParams::seed_sim()).map_err(|e| anyhow!("controller parameters: {e}"))?;
    let mut t = 0.0;
    let mut x = 2.0_f64;
    // Warm up into the filters' running state (as the core's criterion benchmark does).
    for _ in 0..1000 {
        let o = esc.step(t, Some(Measurement { t_s: t, value: 10.0 - 0.5 * (x - 1.0).powi(2) }));
        x += o.ux_mps * 1e-3;
        t += 0.01;
    }
    let n = n.max(1);
    let wall = Instant::now();
    let cpu0 = thread_cpu_ns();
    for _ in 0..n {
        t += 0.01;
        let o = esc.step(black_box(t), Some(Measurement { t_s: t, value: black_box(9.5) }));
        black_box(o);
    }
    let cpu_ns = thread_cpu_ns().saturating_sub(cpu0);
    let wall_ns = wall.elapsed().as_nanos() as f64;
    Ok(TickCost {
        n: u64::from(n),
        ns_per_tick: cpu_ns as f64 / f64::from(n),
        wall_ns_per_tick: wall_ns / f64::from(n),
    })
}

/// `utime + stime` of a process in clock ticks, from `/proc/<pid>/stat`.
pub(crate) fn cpu_ticks(stat: &str) -> Option<u64> {
    // The command name may hold spaces and parentheses: fields start after the last ')'.
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // rest[0] is field 3 (state); utime and stime are fields 14 and 15.
    let utime: u64 = fields.get(11)?.parse().ok()?;
    let stime: u64 = fields.get(12)?.parse().ok()?;
    Some(utime + stime)
}

/// `VmHWM` (peak resident set) in KiB, from `/proc/<pid>/status`.
pub(crate) fn peak_rss_kib(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

pub(crate) fn clock_ticks_per_s() -> f64 {
    match rustix::param::clock_ticks_per_second() {
        0 => 100.0,
        t => t as f64,
    }
}

pub(crate) fn read_proc(pid: u32, file: &str) -> Option<String> {
    std::fs::read_to_string(format!("/proc/{pid}/{file}")).ok()
}

/// What one stack run measured.
#[derive(Debug)]
pub(crate) struct StackRun {
    /// Per-process CPU and peak RSS.
    pub processes: Processes,
    /// The `e2e*` entries, or why they could not be measured.
    pub e2e: std::result::Result<E2e, String>,
}

/// Runs the whole stack for `duration` and reports each process and the sensor-to-wheel
/// latency; `Err` holds the reason the measurement was skipped.
pub(crate) fn stack_run(
    bin_dir: &Path,
    run_dir: PathBuf,
    duration: Duration,
    scheduling: Scheduling,
    shutdown: &Shutdown,
) -> std::result::Result<StackRun, String> {
    for p in Proc::ALL {
        let path = bin_dir.join(p.binary());
        if !path.exists() {
            return Err(format!(
                "{} not found next to the lightseek binary (build the stack's binaries)",
                path.display()
            ));
        }
    }
    let names = ServiceNames::unique("lightseek-bench-stack").map_err(|e| e.to_string())?;
    let mut probe = Probe::open(&names).map_err(|e| format!("bus observer: {e:#}"))?;
    let cfg = StackConfig {
        bin_dir: bin_dir.to_path_buf(),
        run_dir,
        prefix: names.prefix().to_owned(),
        motor: MotorKind::Opencr,
        preset: "tb3".to_owned(),
        design: None,
        seed: Some(1),
        start_heading_rad: None,
        faults: None,
        log_level: "warn".to_owned(),
        timing: true,
    };
    let options = StackOptions { scheduling, ..StackOptions::default() };
    let mut stack = Stack::start_with(cfg.clone(), options).map_err(|e| format!("the stack did not start: {e}"))?;
    let sched = match (scheduling, stack.fifo_refused()) {
        (Scheduling::Normal, _) => "the normal scheduler".to_owned(),
        (Scheduling::AsDeployed, None) => "SCHED_FIFO at the systemd units' priorities, as deployed".to_owned(),
        (Scheduling::AsDeployed, Some(why)) => format!("the normal scheduler (SCHED_FIFO refused: {why})"),
    };
    let died = |stack: &mut Stack| {
        stack.exited().first().map(|(p, status)| {
            let log = std::fs::read_to_string(cfg.log(*p)).unwrap_or_default();
            let last = log.lines().last().unwrap_or("").to_owned();
            format!("{} exited during the run ({status}): {last}", p.binary())
        })
    };
    // Let every process finish its set-up so start-up work is not counted.
    let settle = Instant::now() + Duration::from_secs(1);
    while Instant::now() < settle {
        probe.pump(POLL).map_err(|e| format!("bus observer: {e:#}"))?;
        if let Some(reason) = died(&mut stack) {
            return Err(reason);
        }
    }
    let pids: Vec<(Proc, u32)> = Proc::ALL.iter().filter_map(|p| stack.pid(*p).map(|pid| (*p, pid))).collect();
    let before: Vec<Option<u64>> =
        pids.iter().map(|(_, pid)| read_proc(*pid, "stat").and_then(|s| cpu_ticks(&s))).collect();
    let start = Instant::now();
    while start.elapsed() < duration {
        probe.pump(POLL).map_err(|e| format!("bus observer: {e:#}"))?;
        if shutdown.requested() {
            return Err("interrupted".into());
        }
        if let Some(reason) = died(&mut stack) {
            return Err(reason);
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let tck = clock_ticks_per_s();
    let mut per_process = std::collections::BTreeMap::new();
    for ((p, pid), t0) in pids.iter().zip(before) {
        let t1 = read_proc(*pid, "stat").and_then(|s| cpu_ticks(&s));
        let rss = read_proc(*pid, "status").and_then(|s| peak_rss_kib(&s));
        let cpu_percent = match (t0, t1) {
            (Some(a), Some(b)) => Some(b.saturating_sub(a) as f64 / tck / wall_s * 100.0),
            _ => None,
        };
        per_process.insert(
            p.binary().to_owned(),
            ProcessFootprint { cpu_percent, peak_rss_kib: rss, peak_rss_mb: rss.map(|k| k as f64 / 1024.0) },
        );
    }
    stack.stop();
    if let Some(dir) = std::env::var_os("LIGHTSEEK_BENCH_DUMP_DIR")
        && let Err(e) = dump(Path::new(&dir), &cfg, probe.records())
    {
        // The dump is an aid: failing it must not cost the run's figures.
        eprintln!("bench: LIGHTSEEK_BENCH_DUMP_DIR: {e}");
    }
    Ok(StackRun {
        processes: Processes {
            duration_s: wall_s,
            preset: "tb3".to_owned(),
            motor: MotorKind::Opencr.name().to_owned(),
            per_process,
        },
        e2e: e2e_entries(&cfg, &probe, &sched),
    })
}

/// Writes each command's stamps (`e2e_ages.csv`) and the processes' logs into `dir`.
fn dump(dir: &Path, cfg: &StackConfig, records: &Records) -> std::result::Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("e2e_ages.csv");
    std::fs::write(&path, records.ages_csv()).map_err(|e| format!("{}: {e}", path.display()))?;
    for p in Proc::ALL {
        let log = dir.join(format!("{}.log", p.binary()));
        std::fs::copy(cfg.log(p), &log).map_err(|e| format!("{}: {e}", log.display()))?;
    }
    Ok(())
}

/// Joins the bus records with tb3-sim's timing log into the `e2e*` entries.
fn e2e_entries(cfg: &StackConfig, probe: &Probe, sched: &str) -> std::result::Result<E2e, String> {
    let path = cfg.timing_log();
    let text = std::fs::read_to_string(&path).map_err(|e| format!("tb3-sim's timing log {}: {e}", path.display()))?;
    let timing =
        lightseek_tb3_sim::timing::parse(&text).map_err(|e| format!("tb3-sim's timing log {}: {e}", path.display()))?;
    let joined = e2e::join(probe.records(), &timing).map_err(|e| format!("{e:#}"))?;
    if joined.total.is_empty() {
        return Err(format!(
            "no light sample was followed from its line to the wheels ({} used, {} unmatched)",
            probe.records().commands_with_samples(),
            joined.unmatched
        ));
    }
    // The shipped default's loop period (the tb3 preset's dt_s).
    let loop_period_ns =
        lightseek_daemon::config::DaemonConfig::default().validate().map_err(|e| e.to_string())?.period_ns();
    // The sensor period lightseekd expects of the tb3 preset (its [controller]).
    let sensor_period_ns = lightseek_control::presets::load_controller("tb3")
        .map_or(0, |c| lightseek_control::seconds_to_ns(c.sample_period_s));
    let what = format!("{WHAT}, each under {sched}");
    Ok(joined.entries(&what, loop_period_ns + sensor_period_ns, probe.records().missed_commands))
}

/// What the `e2e` entry measures, for the report.
pub(crate) const WHAT: &str = "a $LUX line written into tb3-sim's light pty -> the wheel command computed from it read by \
                        tb3-sim from the motor pty (OpenCR), through sensor-driver, lightseekd (tb3 preset, 100 Hz) \
                        and motor-bridge";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_fields_after_a_name_with_spaces() {
        let stat = "1234 (tb3 sim) S 1 1234 1234 0 -1 4194304 100 0 0 0 250 75 0 0 20 0 4 0 555 0 0";
        assert_eq!(cpu_ticks(stat), Some(325));
        assert_eq!(cpu_ticks("garbage"), None);
    }

    #[test]
    fn vm_hwm_in_kib() {
        let status = "Name:\tlightseekd\nVmPeak:\t  9000 kB\nVmHWM:\t    5120 kB\nVmRSS:\t 5000 kB\n";
        assert_eq!(peak_rss_kib(status), Some(5120));
        assert_eq!(peak_rss_kib("Name: x\n"), None);
    }

    #[test]
    fn tick_cost_is_positive() -> Result<()> {
        let c = tick_cost(1000)?;
        assert_eq!(c.n, 1000);
        assert!(c.ns_per_tick > 0.0 && c.wall_ns_per_tick > 0.0, "{c:?}");
        Ok(())
    }
}
