//! `lightseek replay FILE.mcap`: the recorded inputs of every tick (its start, its clock
//! origin, the light samples and the wheel state it was handed: `EscTelemetry`'s
//! `t_tick_ns`, `t0_ns`, `light_seq`/`light_count`, `wheel_seq`) fed into the daemon's own
//! per-tick code, `lightseek_daemon::DaemonLoop::step`, with the controller the recording names.
//!
//! The determinism claim: given the same configuration and the same inputs, the tick is a
//! pure function, so every recorded command and telemetry value comes out again with the
//! same bits. Replay checks that and reports the first divergence. With another controller
//! (`--preset`, `--design`, `--config`) it runs the same inputs open loop (the robot does not
//! move differently, so later light samples are still those of the recorded run) and writes
//! the comparison.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use lightseek_bus::{EscTelemetry, LightSample, TelemetryFlags, WheelCommand, WheelState};
use lightseek_daemon::{DaemonConfig, DaemonLoop, ValidDaemonConfig};
use lightseek_record::Recording;

/// Why a recording cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// No telemetry at all.
    #[error("{path}: no telemetry recorded (was lightseekd running?)")]
    NoTelemetry {
        /// The file.
        path: String,
    },
    /// The recording misses the daemon's first ticks.
    #[error(
        "{path}: the recording starts at the daemon's tick {tick}: the controller's state before it is not in the \
         file (replay needs a recording that starts with the daemon)"
    )]
    StartsLate {
        /// The file.
        path: String,
        /// The first recorded tick.
        tick: u64,
    },
    /// A tick's input is not in the recording.
    #[error("{path}: tick {tick} was handed {what}, which is not in the recording (the recorder fell behind)")]
    MissingInput {
        /// The file.
        path: String,
        /// The tick.
        tick: u64,
        /// What is missing.
        what: String,
    },
    /// Ticks are missing between recorded ones.
    #[error("{path}: telemetry of tick {tick} is missing (the recorder fell behind): replay cannot go on past it")]
    MissingTick {
        /// The file.
        path: String,
        /// The missing tick.
        tick: u64,
    },
    /// The recording does not say which controller ran.
    #[error(
        "{path}: the recording does not say which controller ran (no daemon_config): give --config \
         lightseekd.toml or --preset"
    )]
    NoConfig {
        /// The file.
        path: String,
    },
    /// The stored or given daemon config is invalid.
    #[error("{path}: the daemon config: {message}")]
    Config {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// One tick's recorded inputs and outputs.
#[derive(Debug, Clone)]
pub struct TickRecord {
    /// What the daemon published (its inputs included).
    pub telemetry: EscTelemetry,
    /// Its command, if recorded.
    pub command: Option<WheelCommand>,
    /// The light samples it was handed, oldest first.
    pub light: Vec<LightSample>,
    /// The wheel state it was handed.
    pub wheels: Option<WheelState>,
}

/// Forward only: records of a topic are in publish order, and a restarted driver numbers its
/// samples from 1 again, so an earlier record with the same seq is another process' sample.
fn find_from<T>(items: &[T], from: usize, pred: impl Fn(&T) -> bool) -> Option<usize> {
    items[from.min(items.len())..].iter().position(&pred).map(|i| i + from)
}

/// The recording's ticks with their inputs.
#[derive(Debug, Clone)]
pub struct Ticks {
    /// Every tick from the daemon's first on whose inputs are all in the file.
    pub ticks: Vec<TickRecord>,
    /// Ticks after those, left out because the file ends torn before their inputs (the
    /// recorder writes a tick's telemetry and its light samples in different polls).
    pub cut: usize,
}

/// Every tick of the recording with its inputs, from the daemon's first tick on. A file that
/// ends torn (`rec.truncated`) ends at the first tick whose inputs it lacks; in any other file
/// a missing input is an error.
pub fn ticks(rec: &Recording) -> Result<Ticks, ReplayError> {
    let path = rec.path.display().to_string();
    let first = rec.telemetry.first().ok_or_else(|| ReplayError::NoTelemetry { path: path.clone() })?;
    if first.tick != 1 {
        return Err(ReplayError::StartsLate { path, tick: first.tick });
    }
    // A tick's command carries the tick's start; the stop command on the way out has its own.
    let commands: HashMap<u64, WheelCommand> = rec.wheel_cmd.iter().map(|c| (c.t_tick_ns, *c)).collect();
    let mut out = Vec::with_capacity(rec.telemetry.len());
    let (mut light_pos, mut wheel_pos) = (0_usize, 0_usize);
    for (i, (expected_tick, t)) in (1_u64..).zip(&rec.telemetry).enumerate() {
        let cut = |e: ReplayError, out: Vec<TickRecord>| match rec.truncated {
            Some(_) => Ok(Ticks { ticks: out, cut: rec.telemetry.len() - i }),
            None => Err(e),
        };
        if t.tick < expected_tick {
            break; // the daemon restarted: another run
        }
        if t.tick > expected_tick {
            return Err(ReplayError::MissingTick { path, tick: expected_tick });
        }
        let mut light = Vec::new();
        if t.light_count > 0 {
            let n = t.light_count as usize;
            let Some(j) = find_from(&rec.light, light_pos, |s| s.seq == t.light_seq).filter(|j| j + 1 >= n) else {
                let what = format!("light sample seq {} (and the {} before it)", t.light_seq, n - 1);
                return cut(ReplayError::MissingInput { path, tick: t.tick, what }, out);
            };
            light.extend_from_slice(&rec.light[j + 1 - n..=j]);
            light_pos = j + 1;
        }
        let wheels = if t.wheel_seq == 0 {
            None
        } else {
            let Some(j) = find_from(&rec.wheel_state, wheel_pos, |w| w.seq == t.wheel_seq) else {
                let what = format!("wheel state seq {}", t.wheel_seq);
                return cut(ReplayError::MissingInput { path, tick: t.tick, what }, out);
            };
            wheel_pos = j;
            Some(rec.wheel_state[j])
        };
        out.push(TickRecord { telemetry: *t, command: commands.get(&t.t_tick_ns).copied(), light, wheels });
    }
    Ok(Ticks { ticks: out, cut: 0 })
}

/// The daemon config a recording names, with `preset`/`design`/`config` over it.
pub fn daemon_config(
    rec: &Recording,
    config: Option<&Path>,
    preset: Option<&str>,
    design: Option<lightseek_core::Design>,
) -> Result<ValidDaemonConfig, ReplayError> {
    let path = rec.path.display().to_string();
    let err = |message: String| ReplayError::Config { path: path.clone(), message };
    let mut cfg: DaemonConfig = match (config, rec.daemon_config()) {
        (Some(file), _) => {
            let text = std::fs::read_to_string(file).map_err(|e| err(format!("{}: {e}", file.display())))?;
            lightseek_runtime::config::parse_config(&file.display().to_string(), &text)
                .map_err(|e| err(e.to_string()))?
        }
        (None, Some(text)) => {
            lightseek_runtime::config::parse_config("the recording", text).map_err(|e| err(e.to_string()))?
        }
        (None, None) if preset.is_some() => DaemonConfig::default(),
        (None, None) => return Err(ReplayError::NoConfig { path }),
    };
    if let Some(p) = preset {
        cfg.preset = Some(p.to_owned());
        cfg.controller = None;
    }
    if design.is_some() {
        cfg.design = design;
    }
    cfg.validate().map_err(|e| err(e.to_string()))
}

/// The first value that differs between the recording and the replay.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// The daemon's tick.
    pub tick: u64,
    /// Seconds since the first tick.
    pub t_s: f64,
    /// `command.<field>` or `telemetry.<field>`.
    pub field: &'static str,
    /// The recorded value.
    pub recorded: String,
    /// The replayed value.
    pub replayed: String,
}

/// What a bit-identity check found.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Ticks replayed.
    pub ticks: usize,
    /// Commands compared (every field, to the bit).
    pub commands_checked: usize,
    /// Ticks whose command the recorder missed (their telemetry was still compared).
    pub commands_missing: usize,
    /// The first difference, if any.
    pub divergence: Option<Divergence>,
}

fn f(v: f64) -> String {
    format!("{v:e} (0x{:016x})", v.to_bits())
}

fn compare_f64(field: &'static str, a: f64, b: f64) -> Option<(&'static str, String, String)> {
    (a.to_bits() != b.to_bits()).then(|| (field, f(a), f(b)))
}

fn compare_u64(field: &'static str, a: u64, b: u64) -> Option<(&'static str, String, String)> {
    (a != b).then(|| (field, format!("{a:#x}"), format!("{b:#x}")))
}

fn command_diff(rec: &WheelCommand, rep: &WheelCommand) -> Option<(&'static str, String, String)> {
    compare_u64("command.t_tick_ns", rec.t_tick_ns, rep.t_tick_ns)
        .or_else(|| compare_u64("command.t_sample_ns", rec.t_sample_ns, rep.t_sample_ns))
        .or_else(|| compare_f64("command.left_radps", rec.left_radps, rep.left_radps))
        .or_else(|| compare_f64("command.right_radps", rec.right_radps, rep.right_radps))
        .or_else(|| compare_f64("command.linear_mps", rec.linear_mps, rep.linear_mps))
        .or_else(|| compare_f64("command.angular_radps", rec.angular_radps, rep.angular_radps))
        .or_else(|| compare_u64("command.flags", u64::from(rec.flags.bits()), u64::from(rep.flags.bits())))
}

/// Timing flags the daemon sets from its schedule, not from the tick's inputs.
const TIMING_FLAGS: u32 = TelemetryFlags::OVERRUN.bits();

fn telemetry_diff(rec: &EscTelemetry, rep: &EscTelemetry) -> Option<(&'static str, String, String)> {
    compare_u64("telemetry.t_sample_ns", rec.t_sample_ns, rep.t_sample_ns)
        .or_else(|| compare_f64("telemetry.f", rec.f, rep.f))
        .or_else(|| compare_f64("telemetry.fx", rec.fx, rep.fx))
        .or_else(|| compare_f64("telemetry.fy", rec.fy, rep.fy))
        .or_else(|| compare_f64("telemetry.a_x", rec.a_x, rep.a_x))
        .or_else(|| compare_f64("telemetry.a_y", rec.a_y, rep.a_y))
        .or_else(|| compare_f64("telemetry.grad_x", rec.grad_x, rep.grad_x))
        .or_else(|| compare_f64("telemetry.grad_y", rec.grad_y, rep.grad_y))
        .or_else(|| compare_f64("telemetry.j_x", rec.j_x, rep.j_x))
        .or_else(|| compare_f64("telemetry.j_y", rec.j_y, rep.j_y))
        .or_else(|| compare_f64("telemetry.ux_mps", rec.ux_mps, rep.ux_mps))
        .or_else(|| compare_f64("telemetry.uy_mps", rec.uy_mps, rep.uy_mps))
        .or_else(|| compare_f64("telemetry.theta_rad", rec.theta_rad, rep.theta_rad))
        .or_else(|| compare_u64("telemetry.filter_resets", rec.filter_resets.into(), rep.filter_resets.into()))
        .or_else(|| {
            compare_u64(
                "telemetry.flags",
                u64::from(rec.flags.bits() & !TIMING_FLAGS),
                u64::from(rep.flags.bits() & !TIMING_FLAGS),
            )
        })
}

/// The daemon's "light publisher gone" state, re-applied from the recorded `LIGHT_GONE` bit
/// (the iceoryx2 event itself is not a tick input). The daemon zeroes from the event until a
/// sample read after it arrives; its time `at` is not recorded, but every sample a flagged
/// tick was handed was read at or before it and the sample that ends it after it. Handing
/// `light_gone` the newest read time seen so far, raised by each flagged tick's samples,
/// keeps replay's `at` in that same interval: it ends on the same tick.
#[derive(Debug, Default)]
struct GoneReplay {
    newest_read_ns: u64,
}

impl GoneReplay {
    /// Steps `daemon` through one recorded tick.
    fn step(&mut self, daemon: &mut DaemonLoop, t: &TickRecord) -> lightseek_control::TickOutput {
        let handed = t.light.iter().map(|s| s.t_read_ns).max().unwrap_or(0);
        if t.telemetry.flags.contains(TelemetryFlags::LIGHT_GONE) {
            self.newest_read_ns = self.newest_read_ns.max(handed);
            daemon.light_gone(self.newest_read_ns);
        }
        self.newest_read_ns = self.newest_read_ns.max(handed);
        daemon.step(t.telemetry.t_tick_ns, &t.light, t.wheels)
    }
}

/// Runs every recorded tick through `DaemonLoop::step` with `cfg` and compares.
pub fn check(ticks: &[TickRecord], cfg: &ValidDaemonConfig) -> Check {
    let t0 = ticks.first().map_or(0, |t| t.telemetry.t0_ns);
    let first_tick_ns = ticks.first().map_or(0, |t| t.telemetry.t_tick_ns);
    let mut daemon = DaemonLoop::new(cfg, t0);
    let mut gone = GoneReplay::default();
    let mut out = Check { ticks: 0, commands_checked: 0, commands_missing: 0, divergence: None };
    for t in ticks {
        let step = gone.step(&mut daemon, t);
        out.ticks += 1;
        let diff = match &t.command {
            Some(c) => {
                out.commands_checked += 1;
                command_diff(c, &step.command)
            }
            None => {
                out.commands_missing += 1;
                None
            }
        }
        .or_else(|| telemetry_diff(&t.telemetry, &step.telemetry));
        if let Some((field, recorded, replayed)) = diff {
            out.divergence = Some(Divergence {
                tick: t.telemetry.tick,
                t_s: t.telemetry.t_tick_ns.saturating_sub(first_tick_ns) as f64 * 1e-9,
                field,
                recorded,
                replayed,
            });
            break;
        }
    }
    out
}

/// One row of an open-loop comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareRow {
    /// Seconds since the first tick.
    pub t_s: f64,
    /// The recorded run's telemetry.
    pub recorded: EscTelemetry,
    /// The recorded command (zero when not recorded).
    pub recorded_cmd: WheelCommand,
    /// The other controller's telemetry.
    pub replayed: EscTelemetry,
    /// The other controller's command.
    pub replayed_cmd: WheelCommand,
}

/// Runs the recorded inputs through another controller, open loop.
pub fn open_loop(ticks: &[TickRecord], cfg: &ValidDaemonConfig) -> Vec<CompareRow> {
    let t0 = ticks.first().map_or(0, |t| t.telemetry.t0_ns);
    let first_tick_ns = ticks.first().map_or(0, |t| t.telemetry.t_tick_ns);
    let mut daemon = DaemonLoop::new(cfg, t0);
    let mut gone = GoneReplay::default();
    ticks
        .iter()
        .map(|t| {
            let step = gone.step(&mut daemon, t);
            CompareRow {
                t_s: t.telemetry.t_tick_ns.saturating_sub(first_tick_ns) as f64 * 1e-9,
                recorded: t.telemetry,
                recorded_cmd: t.command.unwrap_or_else(WheelCommand::zeroed),
                replayed: step.telemetry,
                replayed_cmd: step.command,
            }
        })
        .collect()
}

/// Writes the comparison as CSV.
pub fn write_comparison(path: &Path, rows: &[CompareRow]) -> std::io::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(
        w,
        "t_s,rec_f,rec_a_x,rec_a_y,rec_linear_mps,rec_angular_radps,new_f,new_a_x,new_a_y,new_linear_mps,new_angular_radps"
    )?;
    for r in rows {
        writeln!(
            w,
            "{:.4},{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            r.recorded.f,
            r.recorded.a_x,
            r.recorded.a_y,
            r.recorded_cmd.linear_mps,
            r.recorded_cmd.angular_radps,
            r.replayed.f,
            r.replayed.a_x,
            r.replayed.a_y,
            r.replayed_cmd.linear_mps,
            r.replayed_cmd.angular_radps
        )?;
    }
    w.flush()
}

/// Where the comparison goes by default: `<file stem>.replay.csv` beside the recording.
pub fn default_comparison_path(file: &Path) -> PathBuf {
    let stem = file.file_stem().map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    file.with_file_name(format!("{stem}.replay.csv"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ticks 1-3, each handed one sample: seq 1 and 2 of one driver, then seq 1 of its
    /// restarted successor, the file ending before that sample.
    fn recording(truncated: bool) -> Recording {
        let sample = |seq, t_read_ns| LightSample { seq, t_read_ns, ..LightSample::zeroed() };
        let tick = |tick, light_seq| EscTelemetry { tick, light_seq, light_count: 1, ..EscTelemetry::zeroed() };
        Recording {
            light: vec![sample(1, 10), sample(2, 20)],
            telemetry: vec![tick(1, 1), tick(2, 2), tick(3, 1)],
            truncated: truncated.then(|| "no footer".to_owned()),
            ..Recording::default()
        }
    }

    #[test]
    fn a_torn_file_ends_at_the_first_tick_it_lacks_inputs_for() {
        let t = ticks(&recording(true)).unwrap();
        // Not the first driver's seq 1: that is another process' sample.
        assert_eq!((t.ticks.len(), t.cut), (2, 1));
        assert_eq!(t.ticks[1].light[0].t_read_ns, 20);
    }

    #[test]
    fn a_whole_file_missing_an_input_is_an_error_naming_the_tick() {
        let e = ticks(&recording(false)).unwrap_err();
        assert!(matches!(e, ReplayError::MissingInput { tick: 3, .. }), "{e}");
    }
}
