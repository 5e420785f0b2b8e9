//! `lightseek-lab bench`: latency and cost figures measured on the machine it runs on, written to
//! `DIR/latency.json` and `DIR/latency.md`. Every comparison runs both sides in the same
//! run, alternating rounds, so ratios hold while absolute figures drift on a shared machine.

mod cost;
mod e2e;
pub(crate) mod footprint;
mod jitter;
mod os;
mod peer;
mod report;
mod stats;
mod wake;
mod wire;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use lightseek_bus::ServiceNames;
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_lab_stack::latency_report::{
    Cost, CostRatio, E2e, Entry, Footprint, JitterLoop, JitterReference, Latency, LatencyReport, PayloadRatio,
    TickCost, Wake, WakeRatio,
};
use lightseek_lab_stack::stack::Scheduling;
use lightseek_runtime::Shutdown;

use stats::{Summary, ratio};

/// Target of iceoryx2 p99 / socket p99 wake-up latency.
const WAKE_RATIO_TARGET: f64 = 1.5;
/// Target of daemon-loop p99 / bare-sleep p99 lateness.
const JITTER_RATIO_TARGET: f64 = 1.2;
/// Target of socket / iceoryx2 CPU per message at the real payload sizes.
const COST_RATIO_TARGET: f64 = 5.0;

#[derive(clap::Args)]
#[command(
    about = "Measure IPC wake-up latency and cost, loop jitter, tick cost and process footprint on this machine",
    args_conflicts_with_subcommands = true
)]
pub(crate) struct Args {
    /// Short run (about 25 s) with a tenth of the samples per figure.
    #[arg(long)]
    quick: bool,
    /// Output directory for latency.json and latency.md (created).
    #[arg(long, default_value = "out/bench")]
    out: PathBuf,
    /// Run only these sections (comma-separated); the others' keys are marked skipped.
    #[arg(long, value_enum, value_delimiter = ',')]
    only: Vec<Section>,
    /// How the whole-stack run (footprint, e2e) schedules its processes: `fifo` as deployed
    /// (SCHED_FIFO at the systemd units' priorities, where the OS allows it), `normal` the
    /// time-sharing scheduler a plain user's laptop gives them.
    #[arg(long, value_enum, default_value_t = Scheduling::AsDeployed)]
    sched: Scheduling,
    #[command(subcommand)]
    peer: Option<Hidden>,
}

/// The parts of a run, in run order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Section {
    Wake,
    Cost,
    Jitter,
    Footprint,
    E2e,
}

#[derive(clap::Subcommand)]
enum Hidden {
    /// The far end of the wake-up benchmark (started by the bench itself).
    #[command(hide = true, subcommand)]
    Peer(peer::PeerCommand),
}

/// Sample counts of one run.
#[derive(Debug, Clone, Copy)]
struct Plan {
    wake: wake::WakeSettings,
    /// The same wake-up at the daemon's 100 Hz, the machine's floor for a command's hop.
    wake_100hz: wake::WakeSettings,
    cost: cost::CostSettings,
    jitter_100hz: jitter::JitterSettings,
    jitter_1khz: jitter::JitterSettings,
    stack_run: Duration,
    ticks: u32,
}

impl Plan {
    fn new(quick: bool) -> Plan {
        let period_ns = 1_000_000; // 1 kHz messages, each waking a sleeping peer
        if quick {
            // About 25 s in a debug build, half of it the six jitter runs (1 s of each loop):
            // every figure of the full run from a tenth of its samples (of its cost messages, a
            // twentieth), for a look and for the test.
            Plan {
                wake: wake::WakeSettings { messages: 1_000, round: 100, warmup: 50, period_ns },
                wake_100hz: wake::WakeSettings { messages: 100, round: 10, warmup: 10, period_ns: 10_000_000 },
                cost: cost::CostSettings { rounds: 5, per_round: 1_000 },
                jitter_100hz: jitter::JitterSettings { ticks: 100, round: 10 },
                jitter_1khz: jitter::JitterSettings { ticks: 1_000, round: 100 },
                stack_run: Duration::from_secs(3),
                ticks: 20_000,
            }
        } else {
            Plan {
                wake: wake::WakeSettings { messages: 10_000, round: 100, warmup: 100, period_ns },
                wake_100hz: wake::WakeSettings { messages: 1_000, round: 10, warmup: 10, period_ns: 10_000_000 },
                cost: cost::CostSettings { rounds: 10, per_round: 10_000 },
                jitter_100hz: jitter::JitterSettings { ticks: 1_000, round: 10 },
                jitter_1khz: jitter::JitterSettings { ticks: 10_000, round: 100 },
                stack_run: Duration::from_secs(30),
                ticks: 200_000,
            }
        }
    }
}

/// A temporary directory removed on drop (sockets, stack logs and ptys live here).
struct RunDir(PathBuf);

impl RunDir {
    fn create() -> Result<RunDir> {
        let dir = std::env::temp_dir().join(format!(
            "lightseek-bench-{}-{}",
            std::process::id(),
            lightseek_runtime::clock::monotonic_ns()
        ));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        Ok(RunDir(dir))
    }
}

impl Drop for RunDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok(); // best effort: a temporary directory
    }
}

pub(crate) fn run(args: &Args) -> Result<()> {
    if let Some(Hidden::Peer(cmd)) = &args.peer {
        return peer::run(cmd);
    }
    let shutdown = Shutdown::install()?;
    let plan = Plan::new(args.quick);
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let run_dir = RunDir::create()?;
    let names = ServiceNames::unique("lightseek-bench")?;
    let started = Instant::now();
    let mut doc = LatencyReport::skipped(report::meta(args.quick, names.prefix()), NOT_SELECTED);

    let selected = |s: Section| args.only.is_empty() || args.only.contains(&s);

    section("ipc wake-up", &shutdown)?;
    let wake = if selected(Section::Wake) { wake::run(plan.wake, &names, &run_dir.0) } else { not_selected() };
    (doc.wake_iceoryx2, doc.wake_uds, doc.wake_ratio_p99) = wake_entries(wake, plan.wake);
    section("ipc wake-up at 100 Hz", &shutdown)?;
    let wake = if selected(Section::Wake) { wake::run(plan.wake_100hz, &names, &run_dir.0) } else { not_selected() };
    (doc.wake_iceoryx2_100hz, doc.wake_uds_100hz, doc.wake_ratio_p99_100hz) = wake_entries(wake, plan.wake_100hz);
    section("ipc cost", &shutdown)?;
    let cost = if selected(Section::Cost) {
        lightseek_bus::create_node("lightseek-bench", SignalHandlingMode::Disabled)
            .map_err(anyhow::Error::from)
            .and_then(|node| cost::run(&node, names.prefix(), plan.cost))
    } else {
        not_selected()
    };
    (doc.cost_iceoryx2, doc.cost_uds, doc.cost_ratio) = cost_entries(cost);
    for (rate_hz, settings, label) in [(100, plan.jitter_100hz, "100hz"), (1000, plan.jitter_1khz, "1khz")] {
        for variant in jitter::Variant::ALL {
            let key = format!("jitter.{label}{}", variant.suffix());
            section(&format!("jitter {label}{}", variant.suffix()), &shutdown)?;
            let outcome = if selected(Section::Jitter) {
                ServiceNames::unique("lightseek-bench-jitter")
                    .map_err(anyhow::Error::from)
                    .and_then(|jitter_names| jitter::run(rate_hz, variant, settings, &jitter_names))
            } else {
                not_selected()
            };
            if let Some((daemon, reference)) = doc.jitter.pair_mut(&key) {
                (*daemon, *reference) = jitter_entries(rate_hz, outcome);
            }
        }
    }
    section("footprint", &shutdown)?;
    if selected(Section::Footprint) || selected(Section::E2e) {
        (doc.footprint, doc.e2e) = stack_entries(&plan, args.sched, &run_dir.0, &shutdown);
    }
    if let (Some(floor), Some(t)) = (doc.wake_uds_100hz.measured(), doc.e2e.tick_to_written.as_mut()) {
        t.info.wake_floor_uds_100hz_p99_us = Some(floor.summary.p99_us);
        t.info.ratio_to_wake_floor = ratio(t.summary.p99_us, floor.summary.p99_us);
    }
    doc.meta.elapsed_s = started.elapsed().as_secs_f64();

    let json_path = args.out.join("latency.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&doc)? + "\n")
        .with_context(|| format!("writing {}", json_path.display()))?;
    let md_path = args.out.join("latency.md");
    std::fs::write(&md_path, report::markdown(&doc)?).with_context(|| format!("writing {}", md_path.display()))?;
    println!("wrote {} and {} in {:.0} s", json_path.display(), md_path.display(), started.elapsed().as_secs_f64());
    Ok(())
}

fn not_selected<T>() -> Result<T> {
    bail!(NOT_SELECTED)
}

fn section(name: &str, shutdown: &Shutdown) -> Result<()> {
    if shutdown.requested() {
        bail!("interrupted before {name}");
    }
    eprintln!("bench: {name} ...");
    Ok(())
}

const NOT_SELECTED: &str = "not selected (--only)";

fn failed<T>(e: &anyhow::Error) -> Entry<T> {
    let msg = format!("{e:#}");
    if msg == NOT_SELECTED { Entry::skipped(msg) } else { Entry::skipped(format!("failed: {msg}")) }
}

/// The iceoryx2, socket and ratio entries of one wake-up run.
type WakeEntries = (Entry<Latency<Wake>>, Entry<Latency<Wake>>, Entry<WakeRatio>);

fn wake_entries(result: Result<wake::WakeResult>, s: wake::WakeSettings) -> WakeEntries {
    match result {
        Ok(r) => {
            let rate_hz = 1e9 / s.period_ns as f64;
            let with = |summary: Summary, transport: &str| {
                Entry::Measured(Latency {
                    summary,
                    info: Wake { transport: transport.to_owned(), rate_hz, sent: s.messages },
                })
            };
            let value = ratio(r.iceoryx2.p99_us, r.uds.p99_us);
            (
                with(
                    r.iceoryx2,
                    "LightSample via TopicPublisher::send (send_copy + notify) to a peer process blocked in \
                     TopicSubscriber::wait_events",
                ),
                with(r.uds, "the same 48 bytes over a Unix stream socket to a peer process blocked in read"),
                Entry::Measured(WakeRatio {
                    value,
                    target_max: WAKE_RATIO_TARGET,
                    met: value.map(|v| v <= WAKE_RATIO_TARGET),
                }),
            )
        }
        Err(e) => (failed(&e), failed(&e), failed(&e)),
    }
}

/// The iceoryx2, socket and ratio entries of the cost run.
type CostEntries = (Entry<Vec<Cost>>, Entry<Vec<Cost>>, Entry<CostRatio>);

fn cost_entries(result: Result<Vec<cost::CostRow>>) -> CostEntries {
    match result {
        Ok(rows) => {
            let list = |ns: fn(&cost::CostRow) -> f64| -> Entry<Vec<Cost>> {
                Entry::Measured(
                    rows.iter()
                        .map(|r| Cost {
                            payload: r.payload.to_owned(),
                            payload_bytes: r.payload_bytes,
                            n: r.n,
                            ns_per_msg: ns(r),
                        })
                        .collect(),
                )
            };
            let per_payload = rows
                .iter()
                .map(|r| PayloadRatio {
                    payload: r.payload.to_owned(),
                    payload_bytes: r.payload_bytes,
                    uds_over_iceoryx2: ratio(r.uds_ns, r.iceoryx2_ns),
                })
                .collect();
            let ratios = CostRatio {
                method: "writer and reader in one thread, one sample in flight, thread CPU time per message \
                         (median of rounds, iceoryx2 and socket rounds alternating); iceoryx2: loan_uninit + \
                         write_payload + send, then receive; socket: send + recv on a SOCK_SEQPACKET socketpair"
                    .to_owned(),
                target_min_at_real_sizes: COST_RATIO_TARGET,
                per_payload,
            };
            (list(|r| r.iceoryx2_ns), list(|r| r.uds_ns), Entry::Measured(ratios))
        }
        Err(e) => (failed(&e), failed(&e), failed(&e)),
    }
}

/// The daemon-loop and reference entries of one jitter variant.
type JitterEntries = (Entry<Latency<JitterLoop>>, Entry<Latency<JitterReference>>);

fn jitter_entries(rate_hz: u32, outcome: Result<jitter::JitterOutcome>) -> JitterEntries {
    match outcome {
        Ok(jitter::JitterOutcome::Measured { daemon, reference }) => (
            Entry::Measured(Latency {
                summary: daemon,
                info: JitterLoop {
                    rate_hz,
                    ratio_p99_vs_reference: ratio(daemon.p99_us, reference.p99_us),
                    target_ratio_max: JITTER_RATIO_TARGET,
                },
            }),
            Entry::Measured(Latency { summary: reference, info: JitterReference { rate_hz } }),
        ),
        Ok(jitter::JitterOutcome::Skipped(reason)) => (Entry::skipped(reason.clone()), Entry::skipped(reason)),
        Err(e) => (failed(&e), failed(&e)),
    }
}

/// The `footprint` and `e2e*` entries: both come from one run of the whole stack.
fn stack_entries(plan: &Plan, scheduling: Scheduling, run_dir: &Path, shutdown: &Shutdown) -> (Footprint, E2e) {
    let tick = match footprint::tick_cost(plan.ticks) {
        Ok(t) => Entry::Measured(TickCost {
            n: t.n,
            ns_per_tick: t.ns_per_tick,
            wall_ns_per_tick: t.wall_ns_per_tick,
            what: "Esc::step with a GEKF update on every call (seed-sim parameters)".to_owned(),
        }),
        Err(e) => failed(&e),
    };
    let bin_dir = std::env::current_exe().ok().and_then(|p| p.parent().map(Path::to_path_buf));
    let run = match bin_dir {
        Some(dir) => footprint::stack_run(&dir, run_dir.join("stack"), plan.stack_run, scheduling, shutdown),
        None => Err("no directory for the lightseek binary".to_owned()),
    };
    match run {
        Ok(r) => {
            let e2e = r.e2e.unwrap_or_else(E2e::skipped);
            (Footprint { tick, processes: Entry::Measured(r.processes) }, e2e)
        }
        Err(reason) => (Footprint { tick, processes: Entry::skipped(reason.clone()) }, E2e::skipped(reason)),
    }
}
