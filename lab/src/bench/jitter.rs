//! Loop jitter: how late each tick starts after its absolute deadline, for a loop shaped like
//! lightseekd's (sleep_until_ns, bus receive_latest, ESC + GEKF step, bus send) against a
//! bare clock_nanosleep loop on the same schedule. The two alternate in rounds on one
//! continuous schedule, so both see the same machine.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Result, anyhow};
use hdrhistogram::Histogram;
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{LightSample, ServiceNames, TopicPublisher, TopicSubscriber, WheelCommand, create_node};
use lightseek_core::{ControllerParams, Esc, Measurement};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_runtime::rt::{self, RtSettings};
use lightseek_runtime::sleep_until_ns;

use super::os::CpuHog;
use super::stats::{self, Summary};

/// SCHED_FIFO priority of the `.fifo` variants (lightseekd's deployed value range).
const FIFO_PRIORITY: u8 = 80;
/// Rate of the stand-in sensor driver feeding the daemon loop.
const FEED_PERIOD_NS: u64 = 10_000_000;

/// What runs beside the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Variant {
    /// Normal scheduler, nothing added.
    Plain,
    /// SCHED_FIFO.
    Fifo,
    /// The loop pinned to CPU 0, a busy thread pinned to CPU 1.
    Loaded,
}

impl Variant {
    pub(crate) const ALL: [Variant; 3] = [Variant::Plain, Variant::Fifo, Variant::Loaded];

    /// Key suffix (`""`, `".fifo"`, `".loaded"`).
    pub(crate) fn suffix(self) -> &'static str {
        match self {
            Variant::Plain => "",
            Variant::Fifo => ".fifo",
            Variant::Loaded => ".loaded",
        }
    }
}

/// How much to measure.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JitterSettings {
    /// Recorded ticks per loop kind.
    pub ticks: u32,
    /// Ticks per round before switching kind.
    pub round: u32,
}

/// Both loops' lateness, or why the variant could not run.
#[derive(Debug, Clone)]
pub(crate) enum JitterOutcome {
    Measured { daemon: Summary, reference: Summary },
    Skipped(String),
}

/// Runs one rate and variant on its own thread (so scheduler settings stay there).
pub(crate) fn run(
    rate_hz: u32,
    variant: Variant,
    settings: JitterSettings,
    names: &ServiceNames,
) -> Result<JitterOutcome> {
    if variant == Variant::Loaded && super::os::cpu_count() < 2 {
        return Ok(JitterOutcome::Skipped("needs 2 CPUs: the hog runs on the other one".into()));
    }
    let period_ns = 1_000_000_000 / u64::from(rate_hz.max(1));
    let prefix = names.prefix().to_owned();
    let stop_feed = Arc::new(AtomicBool::new(false));
    let feeder = spawn_feeder(prefix.clone(), Arc::clone(&stop_feed));
    let hog = (variant == Variant::Loaded).then(|| CpuHog::start(1));
    let worker = std::thread::spawn(move || measure(&prefix, variant, period_ns, settings));
    let outcome = worker.join().map_err(|_| anyhow!("jitter thread panicked"));
    let hog_pinned = hog.map(CpuHog::stop);
    stop_feed.store(true, Ordering::Relaxed);
    let fed = feeder.join().map_err(|_| anyhow!("feeder thread panicked"))?;
    fed.map_err(|e| anyhow!("feeder: {e}"))?;
    if hog_pinned == Some(false) {
        return Ok(JitterOutcome::Skipped("the CPU hog could not be pinned to CPU 1".into()));
    }
    outcome?
}

/// The sensor driver stand-in: light samples at 100 Hz on its own node and thread.
fn spawn_feeder(prefix: String, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<Result<(), String>> {
    std::thread::spawn(move || {
        let names = ServiceNames::new(&prefix).map_err(|e| e.to_string())?;
        let node = create_node("lightseek-bench-feed", SignalHandlingMode::Disabled).map_err(|e| e.to_string())?;
        let publisher = TopicPublisher::open(&node, names.light()).map_err(|e| e.to_string())?;
        let mut deadline = monotonic_ns();
        let mut i: u32 = 0;
        while !stop.load(Ordering::Relaxed) {
            deadline += FEED_PERIOD_NS;
            sleep_until_ns(deadline);
            i = i.wrapping_add(1);
            let value = 10.0 + f64::from(i % 50) * 0.01;
            let sample = LightSample { t_read_ns: monotonic_ns(), device_seq: i, value, ..LightSample::zeroed() };
            publisher.send(sample).map_err(|e| e.to_string())?;
        }
        Ok(())
    })
}

fn measure(prefix: &str, variant: Variant, period_ns: u64, settings: JitterSettings) -> Result<JitterOutcome> {
    match variant {
        Variant::Plain => {}
        Variant::Fifo => {
            let r = rt::apply(&RtSettings { fifo_priority: Some(FIFO_PRIORITY), ..RtSettings::default() });
            if !r.fifo {
                return Ok(JitterOutcome::Skipped(r.warnings.join("; ")));
            }
        }
        Variant::Loaded => {
            let r = rt::apply(&RtSettings { cpu: Some(0), ..RtSettings::default() });
            if !r.pinned {
                return Ok(JitterOutcome::Skipped(r.warnings.join("; ")));
            }
        }
    }
    let names = ServiceNames::new(prefix)?;
    let node = create_node("lightseek-bench-jitter", SignalHandlingMode::Disabled)?;
    let light: TopicSubscriber<LightSample> = TopicSubscriber::open(&node, names.light())?;
    let command: TopicPublisher<WheelCommand> = TopicPublisher::open(&node, names.wheel_cmd())?;
    let mut esc = Esc::new(ControllerParams::seed_sim()).map_err(|e| anyhow!("controller parameters: {e}"))?;
    let mut daemon = stats::new_histogram()?;
    let mut reference = stats::new_histogram()?;
    let t0_ns = monotonic_ns();
    let secs = |ns: u64| ns.saturating_sub(t0_ns) as f64 * 1e-9;
    let mut last_value = 10.0;

    // Let the feeder connect and a few samples arrive before recording.
    std::thread::sleep(Duration::from_millis(50));
    let round = settings.round.max(1);
    let mut left = settings.ticks;
    let mut deadline = monotonic_ns();
    while left > 0 {
        let n = left.min(round);
        for is_daemon in [true, false] {
            let h: &mut Histogram<u64> = if is_daemon { &mut daemon } else { &mut reference };
            for _ in 0..n {
                deadline += period_ns;
                sleep_until_ns(deadline);
                let now = monotonic_ns();
                h.saturating_record(now.saturating_sub(deadline).max(1));
                if now >= deadline + period_ns {
                    // Whole periods missed: skip them, as lightseekd does.
                    deadline += (now - deadline) / period_ns * period_ns;
                }
                if is_daemon {
                    let sample = light.receive_latest()?.map(|l| l.value);
                    let m = sample.map(|s| {
                        last_value = s.value;
                        Measurement { t_s: secs(s.t_read_ns), value: s.value }
                    });
                    let out = esc.step(secs(now), m);
                    let t_ns = monotonic_ns();
                    command.send(WheelCommand {
                        t_ns,
                        t_tick_ns: now,
                        t_sample_ns: sample.map_or(0, |s| s.t_read_ns),
                        linear_mps: out.ux_mps,
                        angular_radps: out.uy_mps,
                        ..WheelCommand::zeroed()
                    })?;
                }
            }
        }
        left -= n;
    }
    std::hint::black_box(last_value);
    Ok(JitterOutcome::Measured { daemon: Summary::of(&daemon), reference: Summary::of(&reference) })
}
