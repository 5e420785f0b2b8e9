//! `latency.json`, the document `lightseek-lab bench` writes: one serde type that the bench
//! writes, `latency.md` is rendered from and the smoke test reads back, so a key can not be
//! renamed on one side only. The JSON keys are the ones docs/benchmarks.md describes; every
//! entry is either its figures or `{"skipped": reason}`.

use std::collections::BTreeMap;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};

/// An entry that was measured, or the reason it was not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Entry<T> {
    /// `{"skipped": reason}`: not selected, not possible on this machine, or failed.
    Skipped {
        /// Why there are no figures.
        skipped: String,
    },
    /// The figures.
    Measured(T),
}

impl<T> Entry<T> {
    /// A skipped entry.
    pub fn skipped(reason: impl Into<String>) -> Self {
        Entry::Skipped { skipped: reason.into() }
    }

    /// The figures, or the reason there are none.
    pub fn as_result(&self) -> Result<&T, &str> {
        match self {
            Entry::Measured(v) => Ok(v),
            Entry::Skipped { skipped } => Err(skipped),
        }
    }

    /// The figures, if measured.
    pub fn measured(&self) -> Option<&T> {
        self.as_result().ok()
    }

    /// Why the entry was skipped, if it was.
    pub fn skip_reason(&self) -> Option<&str> {
        self.as_result().err()
    }
}

/// The six figures of every latency entry, from an HDR histogram of nanosecond samples.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Summary {
    /// Samples recorded.
    pub n: u64,
    /// Median [us].
    pub p50_us: f64,
    /// 90th percentile [us].
    pub p90_us: f64,
    /// 99th percentile [us], what the targets are set on.
    pub p99_us: f64,
    /// 99.9th percentile [us].
    pub p999_us: f64,
    /// Largest sample [us].
    pub max_us: f64,
}

fn us(ns: u64) -> f64 {
    ns as f64 / 1_000.0
}

impl Summary {
    /// Summarises `h`; all zeros for an empty histogram.
    pub fn of(h: &Histogram<u64>) -> Self {
        if h.is_empty() {
            return Self::default();
        }
        Self {
            n: h.len(),
            p50_us: us(h.value_at_quantile(0.50)),
            p90_us: us(h.value_at_quantile(0.90)),
            p99_us: us(h.value_at_quantile(0.99)),
            p999_us: us(h.value_at_quantile(0.999)),
            max_us: us(h.max()),
        }
    }
}

/// A latency entry: the six figures and what this kind of entry adds (`I`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Latency<I> {
    /// The figures.
    #[serde(flatten)]
    pub summary: Summary,
    /// The entry's own keys.
    #[serde(flatten)]
    pub info: I,
}

/// The run's metadata (`meta`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Meta {
    /// When the run started, UTC.
    pub date: String,
    /// The command line that produced the document.
    pub command: String,
    /// `--quick`: fewer samples per figure.
    pub quick: bool,
    /// The CPU model (/proc/cpuinfo).
    pub cpu: String,
    /// CPUs available to the run.
    pub cpus: usize,
    /// Kernel release.
    pub kernel: String,
    /// `release` or `debug`: debug figures are not comparable.
    pub build: String,
    /// The run's unique bus prefix.
    pub bus_prefix: String,
    /// Wall time of the whole run [s].
    pub elapsed_s: f64,
}

/// `ipc.wake.iceoryx2*` and `ipc.wake.uds*`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Wake {
    /// What was sent how.
    pub transport: String,
    /// Message rate.
    pub rate_hz: f64,
    /// Recorded messages sent.
    pub sent: u32,
}

/// `ipc.wake.ratio_p99*`: iceoryx2 p99 over socket p99.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WakeRatio {
    /// The ratio; `null` without a positive socket p99.
    pub value: Option<f64>,
    /// The target: at most this.
    pub target_max: f64,
    /// Whether the target was met; `null` without a ratio.
    pub met: Option<bool>,
}

/// One payload of `ipc.cost.iceoryx2` or `ipc.cost.uds`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cost {
    /// Payload type name.
    pub payload: String,
    /// Its size.
    pub payload_bytes: usize,
    /// Messages moved (all rounds).
    pub n: u64,
    /// Median over rounds of thread CPU per message [ns].
    pub ns_per_msg: f64,
}

/// `ipc.cost.ratio`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostRatio {
    /// How both sides were measured.
    pub method: String,
    /// The target: socket / iceoryx2 at least this at the real payload sizes.
    pub target_min_at_real_sizes: f64,
    /// One ratio per payload, smallest first.
    pub per_payload: Vec<PayloadRatio>,
}

/// One payload's socket / iceoryx2 cost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PayloadRatio {
    /// Payload type name.
    pub payload: String,
    /// Its size.
    pub payload_bytes: usize,
    /// The ratio; `null` when iceoryx2's cost was not positive.
    pub uds_over_iceoryx2: Option<f64>,
}

/// `jitter.{rate}{variant}`: lightseekd's loop shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JitterLoop {
    /// Loop rate.
    pub rate_hz: u32,
    /// This loop's p99 over the bare sleep's; `null` without a reference p99.
    pub ratio_p99_vs_reference: Option<f64>,
    /// The target for that ratio: at most this.
    pub target_ratio_max: f64,
}

/// `jitter.{rate}{variant}.reference`: the bare sleep on the same schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JitterReference {
    /// Loop rate.
    pub rate_hz: u32,
}

/// A daemon-loop entry of `jitter.*`.
pub type JitterLoopEntry = Entry<Latency<JitterLoop>>;
/// A `.reference` entry of `jitter.*`.
pub type JitterReferenceEntry = Entry<Latency<JitterReference>>;

/// One loop kind's pair of jitter entries.
#[derive(Debug, Clone, PartialEq)]
pub struct JitterPair<'a> {
    /// `jitter.{rate}{variant}`.
    pub key: &'static str,
    /// The daemon-shaped loop.
    pub daemon: &'a Entry<Latency<JitterLoop>>,
    /// `{key}.reference`.
    pub reference_key: &'static str,
    /// The bare sleep.
    pub reference: &'a Entry<Latency<JitterReference>>,
}

/// The twelve `jitter.*` entries: 100 Hz and 1 kHz, each plain, SCHED_FIFO and loaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // The JSON key says it; the values are JitterLoop / JitterReference.
pub struct Jitter {
    #[serde(rename = "jitter.100hz")]
    pub hz100: Entry<Latency<JitterLoop>>,
    #[serde(rename = "jitter.100hz.reference")]
    pub hz100_reference: Entry<Latency<JitterReference>>,
    #[serde(rename = "jitter.100hz.fifo")]
    pub hz100_fifo: Entry<Latency<JitterLoop>>,
    #[serde(rename = "jitter.100hz.fifo.reference")]
    pub hz100_fifo_reference: Entry<Latency<JitterReference>>,
    #[serde(rename = "jitter.100hz.loaded")]
    pub hz100_loaded: Entry<Latency<JitterLoop>>,
    #[serde(rename = "jitter.100hz.loaded.reference")]
    pub hz100_loaded_reference: Entry<Latency<JitterReference>>,
    #[serde(rename = "jitter.1khz")]
    pub khz1: Entry<Latency<JitterLoop>>,
    #[serde(rename = "jitter.1khz.reference")]
    pub khz1_reference: Entry<Latency<JitterReference>>,
    #[serde(rename = "jitter.1khz.fifo")]
    pub khz1_fifo: Entry<Latency<JitterLoop>>,
    #[serde(rename = "jitter.1khz.fifo.reference")]
    pub khz1_fifo_reference: Entry<Latency<JitterReference>>,
    #[serde(rename = "jitter.1khz.loaded")]
    pub khz1_loaded: Entry<Latency<JitterLoop>>,
    #[serde(rename = "jitter.1khz.loaded.reference")]
    pub khz1_loaded_reference: Entry<Latency<JitterReference>>,
}

/// The jitter keys, in [`Jitter::pairs`] order: (loop, reference).
pub const JITTER_KEYS: [(&str, &str); 6] = [
    ("jitter.100hz", "jitter.100hz.reference"),
    ("jitter.100hz.fifo", "jitter.100hz.fifo.reference"),
    ("jitter.100hz.loaded", "jitter.100hz.loaded.reference"),
    ("jitter.1khz", "jitter.1khz.reference"),
    ("jitter.1khz.fifo", "jitter.1khz.fifo.reference"),
    ("jitter.1khz.loaded", "jitter.1khz.loaded.reference"),
];

impl Jitter {
    /// Every entry skipped for `reason`.
    pub fn skipped(reason: &str) -> Self {
        let (d, r) = (|| Entry::skipped(reason), || Entry::skipped(reason));
        Jitter {
            hz100: d(),
            hz100_reference: r(),
            hz100_fifo: d(),
            hz100_fifo_reference: r(),
            hz100_loaded: d(),
            hz100_loaded_reference: r(),
            khz1: d(),
            khz1_reference: r(),
            khz1_fifo: d(),
            khz1_fifo_reference: r(),
            khz1_loaded: d(),
            khz1_loaded_reference: r(),
        }
    }

    fn slots(&self) -> [(&JitterLoopEntry, &JitterReferenceEntry); 6] {
        [
            (&self.hz100, &self.hz100_reference),
            (&self.hz100_fifo, &self.hz100_fifo_reference),
            (&self.hz100_loaded, &self.hz100_loaded_reference),
            (&self.khz1, &self.khz1_reference),
            (&self.khz1_fifo, &self.khz1_fifo_reference),
            (&self.khz1_loaded, &self.khz1_loaded_reference),
        ]
    }

    /// The pairs with their keys: 100 Hz then 1 kHz, each plain, `.fifo`, `.loaded`.
    pub fn pairs(&self) -> Vec<JitterPair<'_>> {
        JITTER_KEYS
            .iter()
            .zip(self.slots())
            .map(|((key, reference_key), (daemon, reference))| JitterPair { key, daemon, reference_key, reference })
            .collect()
    }

    /// The pair stored under `key` (one of [`JITTER_KEYS`]' first names), for the bench to fill.
    pub fn pair_mut(&mut self, key: &str) -> Option<(&mut JitterLoopEntry, &mut JitterReferenceEntry)> {
        let i = JITTER_KEYS.iter().position(|(k, _)| *k == key)?;
        let slots = [
            (&mut self.hz100, &mut self.hz100_reference),
            (&mut self.hz100_fifo, &mut self.hz100_fifo_reference),
            (&mut self.hz100_loaded, &mut self.hz100_loaded_reference),
            (&mut self.khz1, &mut self.khz1_reference),
            (&mut self.khz1_fifo, &mut self.khz1_fifo_reference),
            (&mut self.khz1_loaded, &mut self.khz1_loaded_reference),
        ];
        slots.into_iter().nth(i)
    }
}

/// `footprint`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Footprint {
    /// The controller step's CPU cost.
    pub tick: Entry<TickCost>,
    /// Each stack process' CPU and memory during a short run.
    pub processes: Entry<Processes>,
}

/// `footprint.tick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickCost {
    /// Ticks measured.
    pub n: u64,
    /// Thread CPU per tick [ns].
    pub ns_per_tick: f64,
    /// Wall time per tick [ns] (includes preemption on a shared machine).
    pub wall_ns_per_tick: f64,
    /// What one tick is.
    pub what: String,
}

/// `footprint.processes`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Processes {
    /// Measured span [s].
    pub duration_s: f64,
    /// The preset the stack ran.
    pub preset: String,
    /// The motor device it drove.
    pub motor: String,
    /// By binary name.
    pub per_process: BTreeMap<String, ProcessFootprint>,
}

/// One process' share.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcessFootprint {
    /// CPU time over wall time [% of one core]; `null` if /proc could not be read.
    pub cpu_percent: Option<f64>,
    /// Peak resident set (VmHWM) [KiB].
    pub peak_rss_kib: Option<u64>,
    /// The same in MiB.
    pub peak_rss_mb: Option<f64>,
}

/// The hops of the sensor-to-wheel path, in path order: key suffix (`e2e.hops.{name}`) and
/// what it spans.
pub const HOPS: [(&str, &str); 6] = [
    ("line_to_read", "tb3-sim wrote the $LUX line into the pty -> sensor-driver's read returned it (t_read_ns)"),
    ("read_to_publish", "t_read_ns -> sensor-driver hands the sample to iceoryx2 (t_publish_ns)"),
    ("publish_to_use", "t_publish_ns -> start of the daemon tick that used the sample (t_tick_ns)"),
    ("tick_to_publish", "t_tick_ns -> the daemon publishes the command (WheelCommand.t_ns)"),
    ("command_to_written", "WheelCommand.t_ns -> motor-bridge's write of its bytes returned (t_cmd_written_ns)"),
    ("written_to_device", "t_cmd_written_ns -> tb3-sim read the command write from the motor pty"),
];

/// `e2e`: the whole path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct E2eTotal {
    /// The path measured.
    pub what: String,
    /// Samples the daemon used that could not be followed to the device.
    pub unmatched_samples: u64,
    /// Commands the observer missed (their samples are not matched).
    pub missed_commands: u64,
}

/// `e2e.tick_to_written`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TickToWritten {
    /// The span.
    pub what: String,
    /// The target: p99 at most this [us].
    pub target_p99_us: f64,
    /// Whether it was met.
    pub met: bool,
    /// `ipc.wake.uds.100hz`'s p99 [us], the machine's floor for the hop that wakes the bridge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wake_floor_uds_100hz_p99_us: Option<f64>,
    /// p99 / `wake_floor_uds_100hz_p99_us` (issue 14: at most [`TICK_TO_WRITTEN_FLOOR_RATIO_MAX`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ratio_to_wake_floor: Option<f64>,
}

/// Issue 14: `e2e.tick_to_written` p99 at most this many times the same run's
/// `ipc.wake.uds.100hz` p99 (the path holds one cross-process wake-up).
pub const TICK_TO_WRITTEN_FLOOR_RATIO_MAX: f64 = 1.5;
/// Issue 14: `e2e.sample_age` p99 at most this [us] (the tick phase-locked to the samples).
pub const SAMPLE_AGE_P99_TARGET_US: f64 = 1_000.0;
/// Issue 14: `e2e` p50 and p99 at most these [us].
pub const E2E_P50_TARGET_US: f64 = 600.0;
/// See [`E2E_P50_TARGET_US`].
pub const E2E_P99_TARGET_US: f64 = 1_500.0;

/// `e2e.sample_age`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleAge {
    /// The span.
    pub what: String,
    /// One loop period plus one sensor period [us].
    pub bound_us: f64,
    /// Whether the largest age stayed within the bound.
    pub met: bool,
}

/// `e2e.hops.{name}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hop {
    /// The span.
    pub what: String,
}

/// The `e2e*` entries. Only `e2e` is there when the path could not be measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // The JSON key says it.
pub struct E2e {
    #[serde(rename = "e2e")]
    pub total: Entry<Latency<E2eTotal>>,
    #[serde(rename = "e2e.tick_to_written", default, skip_serializing_if = "Option::is_none")]
    pub tick_to_written: Option<Latency<TickToWritten>>,
    #[serde(rename = "e2e.sample_age", default, skip_serializing_if = "Option::is_none")]
    pub sample_age: Option<Latency<SampleAge>>,
    #[serde(rename = "e2e.hops.line_to_read", default, skip_serializing_if = "Option::is_none")]
    pub line_to_read: Option<Latency<Hop>>,
    #[serde(rename = "e2e.hops.read_to_publish", default, skip_serializing_if = "Option::is_none")]
    pub read_to_publish: Option<Latency<Hop>>,
    #[serde(rename = "e2e.hops.publish_to_use", default, skip_serializing_if = "Option::is_none")]
    pub publish_to_use: Option<Latency<Hop>>,
    #[serde(rename = "e2e.hops.tick_to_publish", default, skip_serializing_if = "Option::is_none")]
    pub tick_to_publish: Option<Latency<Hop>>,
    #[serde(rename = "e2e.hops.command_to_written", default, skip_serializing_if = "Option::is_none")]
    pub command_to_written: Option<Latency<Hop>>,
    #[serde(rename = "e2e.hops.written_to_device", default, skip_serializing_if = "Option::is_none")]
    pub written_to_device: Option<Latency<Hop>>,
    /// Consecutive daemon ticks' `t_tick_ns` apart: the loop's period as it ran.
    #[serde(rename = "e2e.tick_period", default, skip_serializing_if = "Option::is_none")]
    pub tick_period: Option<Latency<Hop>>,
}

impl E2e {
    /// Not measured, for `reason`.
    pub fn skipped(reason: impl Into<String>) -> Self {
        E2e {
            total: Entry::skipped(reason),
            tick_to_written: None,
            sample_age: None,
            line_to_read: None,
            read_to_publish: None,
            publish_to_use: None,
            tick_to_publish: None,
            command_to_written: None,
            written_to_device: None,
            tick_period: None,
        }
    }

    /// The hops in [`HOPS`] order, with their keys (`e2e.hops.{name}`) and descriptions.
    pub fn hops(&self) -> [(String, &'static str, Option<&Latency<Hop>>); 6] {
        let slots = [
            &self.line_to_read,
            &self.read_to_publish,
            &self.publish_to_use,
            &self.tick_to_publish,
            &self.command_to_written,
            &self.written_to_device,
        ];
        let mut i = 0;
        slots.map(|slot| {
            let (name, what) = HOPS[i];
            i += 1;
            (format!("e2e.hops.{name}"), what, slot.as_ref())
        })
    }

    /// The hop slots in [`HOPS`] order, for the bench to fill.
    pub fn hops_mut(&mut self) -> [&mut Option<Latency<Hop>>; 6] {
        [
            &mut self.line_to_read,
            &mut self.read_to_publish,
            &mut self.publish_to_use,
            &mut self.tick_to_publish,
            &mut self.command_to_written,
            &mut self.written_to_device,
        ]
    }
}

/// The whole of `latency.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyReport {
    /// The run.
    pub meta: Meta,
    /// Wake-up at 1 kHz through iceoryx2.
    #[serde(rename = "ipc.wake.iceoryx2")]
    pub wake_iceoryx2: Entry<Latency<Wake>>,
    /// Wake-up at 1 kHz through a Unix socket.
    #[serde(rename = "ipc.wake.uds")]
    pub wake_uds: Entry<Latency<Wake>>,
    /// Their p99 ratio.
    #[serde(rename = "ipc.wake.ratio_p99")]
    pub wake_ratio_p99: Entry<WakeRatio>,
    /// Wake-up at 100 Hz through iceoryx2.
    #[serde(rename = "ipc.wake.iceoryx2.100hz")]
    pub wake_iceoryx2_100hz: Entry<Latency<Wake>>,
    /// Wake-up at 100 Hz through a Unix socket: the floor of a hop that wakes a process.
    #[serde(rename = "ipc.wake.uds.100hz")]
    pub wake_uds_100hz: Entry<Latency<Wake>>,
    /// Their p99 ratio.
    #[serde(rename = "ipc.wake.ratio_p99.100hz")]
    pub wake_ratio_p99_100hz: Entry<WakeRatio>,
    /// iceoryx2 CPU per message, per payload.
    #[serde(rename = "ipc.cost.iceoryx2")]
    pub cost_iceoryx2: Entry<Vec<Cost>>,
    /// Socket CPU per message, per payload.
    #[serde(rename = "ipc.cost.uds")]
    pub cost_uds: Entry<Vec<Cost>>,
    /// Socket over iceoryx2, per payload.
    #[serde(rename = "ipc.cost.ratio")]
    pub cost_ratio: Entry<CostRatio>,
    /// Loop jitter.
    #[serde(flatten)]
    pub jitter: Jitter,
    /// Tick cost and per-process footprint.
    pub footprint: Footprint,
    /// Sensor line to wheel bytes.
    #[serde(flatten)]
    pub e2e: E2e,
}

impl LatencyReport {
    /// A document with every entry skipped for `reason`; the bench fills in what it measures.
    pub fn skipped(meta: Meta, reason: &str) -> Self {
        LatencyReport {
            meta,
            wake_iceoryx2: Entry::skipped(reason),
            wake_uds: Entry::skipped(reason),
            wake_ratio_p99: Entry::skipped(reason),
            wake_iceoryx2_100hz: Entry::skipped(reason),
            wake_uds_100hz: Entry::skipped(reason),
            wake_ratio_p99_100hz: Entry::skipped(reason),
            cost_iceoryx2: Entry::skipped(reason),
            cost_uds: Entry::skipped(reason),
            cost_ratio: Entry::skipped(reason),
            jitter: Jitter::skipped(reason),
            footprint: Footprint { tick: Entry::skipped(reason), processes: Entry::skipped(reason) },
            e2e: E2e::skipped(reason),
        }
    }

    /// The four wake-up entries with their keys: 1 kHz then 100 Hz, iceoryx2 then socket.
    pub fn wake(&self) -> [(&'static str, &Entry<Latency<Wake>>); 4] {
        [
            ("ipc.wake.iceoryx2", &self.wake_iceoryx2),
            ("ipc.wake.uds", &self.wake_uds),
            ("ipc.wake.iceoryx2.100hz", &self.wake_iceoryx2_100hz),
            ("ipc.wake.uds.100hz", &self.wake_uds_100hz),
        ]
    }

    /// Every latency entry present, with its key: the figures, or why they are missing.
    pub fn latencies(&self) -> Vec<(String, Result<&Summary, &str>)> {
        let mut out: Vec<(String, Result<&Summary, &str>)> =
            self.wake().iter().map(|(k, e)| ((*k).to_owned(), e.as_result().map(|l| &l.summary))).collect();
        for p in self.jitter.pairs() {
            out.push((p.key.to_owned(), p.daemon.as_result().map(|l| &l.summary)));
            out.push((p.reference_key.to_owned(), p.reference.as_result().map(|l| &l.summary)));
        }
        out.push(("e2e".to_owned(), self.e2e.total.as_result().map(|l| &l.summary)));
        if let Some(t) = &self.e2e.tick_to_written {
            out.push(("e2e.tick_to_written".to_owned(), Ok(&t.summary)));
        }
        if let Some(a) = &self.e2e.sample_age {
            out.push(("e2e.sample_age".to_owned(), Ok(&a.summary)));
        }
        for (key, _, hop) in self.e2e.hops() {
            if let Some(h) = hop {
                out.push((key, Ok(&h.summary)));
            }
        }
        if let Some(p) = &self.e2e.tick_period {
            out.push(("e2e.tick_period".to_owned(), Ok(&p.summary)));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn latency<I>(info: I) -> Latency<I> {
        Latency { summary: Summary { n: 3, p50_us: 1.0, p90_us: 2.0, p99_us: 3.0, p999_us: 4.0, max_us: 5.0 }, info }
    }

    fn measured() -> LatencyReport {
        let mut r =
            LatencyReport::skipped(Meta { command: "lightseek-lab bench".into(), cpus: 2, ..Meta::default() }, "x");
        r.wake_uds_100hz = Entry::Measured(latency(Wake { transport: "uds".into(), rate_hz: 100.0, sent: 3 }));
        r.wake_ratio_p99 = Entry::Measured(WakeRatio { value: None, target_max: 1.5, met: None });
        r.cost_uds =
            Entry::Measured(vec![Cost { payload: "Bytes64".into(), payload_bytes: 64, n: 9, ns_per_msg: 1.5 }]);
        r.jitter.khz1_fifo = Entry::Measured(latency(JitterLoop {
            rate_hz: 1000,
            ratio_p99_vs_reference: Some(1.1),
            target_ratio_max: 1.2,
        }));
        r.e2e.total =
            Entry::Measured(latency(E2eTotal { what: "path".into(), unmatched_samples: 1, missed_commands: 0 }));
        r.e2e.tick_to_written = Some(latency(TickToWritten {
            what: "t".into(),
            target_p99_us: 100.0,
            met: true,
            wake_floor_uds_100hz_p99_us: Some(3.0),
            ratio_to_wake_floor: None,
        }));
        for slot in r.e2e.hops_mut() {
            *slot = Some(latency(Hop { what: "hop".into() }));
        }
        r
    }

    #[test]
    fn a_report_reads_back_as_written() {
        let r = measured();
        let text = serde_json::to_string_pretty(&r).unwrap();
        let back: LatencyReport = serde_json::from_str(&text).unwrap();
        assert_eq!(back, r);
        let skipped = LatencyReport::skipped(Meta::default(), "not selected (--only)");
        assert_eq!(serde_json::from_str::<LatencyReport>(&serde_json::to_string(&skipped).unwrap()).unwrap(), skipped);
    }

    #[test]
    fn the_keys_are_the_documented_ones() {
        let v = serde_json::to_value(measured()).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        for (k, _) in measured().latencies() {
            assert!(keys.contains(&k.as_str()), "{k} not among {keys:?}");
        }
        for k in ["meta", "ipc.wake.ratio_p99.100hz", "ipc.cost.iceoryx2", "ipc.cost.ratio", "footprint"] {
            assert!(keys.contains(&k), "{k}");
        }
        // meta, wake, cost, jitter, footprint, e2e, e2e.tick_to_written (no sample_age), hops.
        assert_eq!(keys.len(), 1 + 6 + 3 + 12 + 1 + 1 + 1 + 6, "{keys:?}");
        assert_eq!(v["ipc.wake.uds.100hz"]["p99_us"], serde_json::json!(3.0));
        assert_eq!(v["ipc.wake.uds.100hz"]["transport"], serde_json::json!("uds"));
        assert_eq!(v["ipc.wake.ratio_p99"]["value"], serde_json::Value::Null);
        assert_eq!(v["ipc.wake.uds"]["skipped"], serde_json::json!("x"));
        assert_eq!(v["jitter.1khz.fifo"]["ratio_p99_vs_reference"], serde_json::json!(1.1));
        assert_eq!(v["e2e.hops.written_to_device"]["what"], serde_json::json!("hop"));
        assert_eq!(v["e2e.tick_to_written"]["wake_floor_uds_100hz_p99_us"], serde_json::json!(3.0));
        assert_eq!(v["footprint"]["processes"]["skipped"], serde_json::json!("x"));
    }

    #[test]
    fn an_unmeasured_path_has_only_its_e2e_entry() {
        let v = serde_json::to_value(LatencyReport::skipped(Meta::default(), "later")).unwrap();
        let e2e: Vec<&String> = v.as_object().unwrap().keys().filter(|k| k.starts_with("e2e")).collect();
        assert_eq!(e2e, ["e2e"]);
    }

    #[test]
    fn jitter_pairs_and_slots_agree() {
        let mut j = Jitter::skipped("x");
        if let Some((d, _)) = j.pair_mut("jitter.1khz.loaded") {
            *d = Entry::skipped("loaded");
        }
        let pairs = j.pairs();
        assert_eq!(pairs[5].key, "jitter.1khz.loaded");
        assert_eq!(pairs[5].daemon.skip_reason(), Some("loaded"));
        let v = serde_json::to_value(&j).unwrap();
        assert_eq!(v["jitter.1khz.loaded"]["skipped"], serde_json::json!("loaded"));
        assert!(j.pair_mut("jitter.2khz").is_none());
    }
}
