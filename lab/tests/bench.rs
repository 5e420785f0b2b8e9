//! `lightseek-lab bench --quick` end to end: both files are written, latency.json reads back as
//! the bench's own document type (so every key is present, or says why it was skipped) and
//! every latency entry's figures are consistent. Targets are
//! reported, not asserted: absolute timings depend on the machine.

#![allow(clippy::expect_used)] // A test crate: its helper fails the test on any error.

use std::collections::HashMap;
use std::path::Path;
use std::time::Duration;

use lightseek_lab_stack::latency_report::{Cost, Entry, LatencyReport, Summary};
use lightseek_testkit::process::Spawn;

/// The latency entries the quick run must have (measured or skipped with a reason).
const LATENCY_KEYS: [&str; 14] = [
    "ipc.wake.iceoryx2",
    "ipc.wake.uds",
    "jitter.100hz",
    "jitter.100hz.reference",
    "jitter.100hz.fifo",
    "jitter.100hz.fifo.reference",
    "jitter.100hz.loaded",
    "jitter.100hz.loaded.reference",
    "jitter.1khz",
    "jitter.1khz.reference",
    "jitter.1khz.fifo",
    "jitter.1khz.fifo.reference",
    "jitter.1khz.loaded",
    "jitter.1khz.loaded.reference",
];

const E2E_HOPS: [&str; 6] =
    ["line_to_read", "read_to_publish", "publish_to_use", "tick_to_publish", "command_to_written", "written_to_device"];

/// Checks one latency entry's figures. `zero_median_possible` is for an e2e hop between stamps
/// that two processes take: the bench counts a hop whose stamps raced as 0 (docs/benchmarks.md),
/// and `written_to_device` races most of the time on a fast machine (the device's read returns
/// before the bridge's write does), so its median may be 0.
fn check_latency_with(key: &str, figures: Result<&Summary, &str>, zero_median_possible: bool) {
    let s = match figures {
        Err(reason) => {
            assert!(!reason.is_empty(), "{key}: empty skip reason");
            return;
        }
        Ok(s) => s,
    };
    for (f, x) in [("p50_us", s.p50_us), ("p90_us", s.p90_us), ("p99_us", s.p99_us), ("p999_us", s.p999_us)] {
        assert!(x.is_finite() && x >= 0.0, "{key}.{f} = {x}");
    }
    assert!(s.max_us.is_finite(), "{key}: {s:?}");
    assert!(s.n >= 1, "{key}: no samples");
    assert!(
        s.p50_us <= s.p90_us && s.p90_us <= s.p99_us && s.p99_us <= s.p999_us && s.p999_us <= s.max_us,
        "{key}: {s:?}"
    );
    if !zero_median_possible {
        assert!(s.p50_us > 0.0, "{key}: zero median");
    }
}

fn check_latency(key: &str, figures: Result<&Summary, &str>) {
    check_latency_with(key, figures, false);
}

fn check_cost(key: &str, v: &Entry<Vec<Cost>>) {
    let Some(rows) = v.measured() else {
        return;
    };
    let sizes: Vec<usize> = rows.iter().map(|r| r.payload_bytes).collect();
    assert_eq!(sizes, [48, 64, 72, 1024, 16384, 65536], "{key}");
    for r in rows {
        assert!(r.ns_per_msg.is_finite() && r.ns_per_msg > 0.0, "{key}: {r:?}");
    }
}

/// Runs the bench; returns latency.json, read with the type the bench wrote it with, and the
/// bench's pid.
fn run_quick(dir: &Path) -> (LatencyReport, u32) {
    // The dump's directory is not there: the bench makes it.
    let bench = Spawn::bin("lightseek-lab")
        .args(["bench", "--quick", "--out"])
        .arg(dir)
        .env("LIGHTSEEK_BENCH_DUMP_DIR", dir.join("dump").join("stack"))
        .spawn();
    let pid = bench.pid();
    // Far beyond a quick run's minute or two: only a hang reaches it (and is killed).
    let out = bench.finish(Duration::from_secs(900));
    assert!(out.status.success(), "{}", out.stderr);
    let text = std::fs::read_to_string(dir.join("latency.json")).expect("latency.json written");
    (serde_json::from_str(&text).unwrap_or_else(|e| panic!("latency.json parses: {e}\n{text}")), pid)
}

#[test]
fn quick_run_writes_every_entry_with_consistent_figures() {
    let dir = lightseek_testkit::temp_dir("lightseek-bench-test-quick");
    let (doc, pid) = run_quick(dir.path());
    let latencies: HashMap<String, Result<&Summary, &str>> = doc.latencies().into_iter().collect();
    for key in LATENCY_KEYS {
        check_latency(key, *latencies.get(key).unwrap_or_else(|| panic!("latency.json lacks {key}")));
    }
    // Nothing outside this binary is needed for these: they must really have been measured.
    for key in ["ipc.wake.iceoryx2", "ipc.wake.uds", "jitter.100hz", "jitter.1khz.reference"] {
        assert_eq!(latencies[key].err(), None, "{key} was skipped");
    }
    check_cost("ipc.cost.iceoryx2", &doc.cost_iceoryx2);
    check_cost("ipc.cost.uds", &doc.cost_uds);
    assert!(doc.cost_iceoryx2.measured().is_some(), "cost was skipped: {:?}", doc.cost_iceoryx2);
    let ratio = doc.wake_ratio_p99.measured().and_then(|r| r.value);
    assert!(ratio.is_some_and(|r| r.is_finite() && r > 0.0), "{ratio:?}");

    let tick = doc.footprint.tick.measured().map_or(f64::NAN, |t| t.ns_per_tick);
    assert!(tick.is_finite() && tick > 0.0, "{:?}", doc.footprint);
    if let Some(procs) = doc.footprint.processes.measured() {
        for name in ["tb3-sim", "motor-bridge", "sensor-driver", "lightseekd"] {
            let rss = procs.per_process.get(name).and_then(|p| p.peak_rss_kib).unwrap_or(0);
            assert!(rss > 0, "{name}: {procs:?}");
        }
        // The stack ran, so every sample path must have been followed.
        let e2e =
            doc.e2e.total.measured().unwrap_or_else(|| panic!("e2e skipped although the stack ran: {:?}", doc.e2e));
        let keys = ["e2e", "e2e.tick_to_written", "e2e.sample_age"]
            .into_iter()
            .map(|k| (k.to_owned(), false))
            .chain(E2E_HOPS.iter().map(|h| (format!("e2e.hops.{h}"), true)));
        for (key, is_hop) in keys {
            let v = *latencies.get(&key).unwrap_or_else(|| panic!("latency.json lacks {key}"));
            check_latency_with(&key, v, is_hop);
            // Each part lies within the whole path's range.
            let p50 = v.map_or(f64::NAN, |s| s.p50_us);
            assert!(p50 <= e2e.summary.max_us, "{key}: {v:?} vs e2e {e2e:?}");
        }
        // The run at the tb3 preset's 50 Hz sensor (3 s: about 150 samples): at least 40 % of
        // them followed end to end.
        let samples = procs.duration_s * 50.0;
        assert!(e2e.summary.n as f64 >= 0.4 * samples, "{} of ~{samples:.0} samples: {e2e:?}", e2e.summary.n);
        let age_max = doc.e2e.sample_age.as_ref().map_or(f64::NAN, |a| a.summary.max_us);
        assert!(age_max < 1e6, "a sample was used {age_max} us after it was read");
        // The dump: a row per command after the header, and the four processes' logs.
        let dump = dir.path().join("dump").join("stack");
        let ages = std::fs::read_to_string(dump.join("e2e_ages.csv")).expect("e2e_ages.csv dumped");
        assert!(ages.lines().count() > 100, "{} rows dumped", ages.lines().count());
        for name in ["tb3-sim", "motor-bridge", "sensor-driver", "lightseekd"] {
            assert!(dump.join(format!("{name}.log")).exists(), "{name}.log not dumped");
        }
    }

    let md = std::fs::read_to_string(dir.path().join("latency.md")).expect("latency.md written");
    assert!(md.contains("| `ipc.wake.iceoryx2` |") && md.contains("| `jitter.1khz.reference` |"), "{md}");
    // The run removed its temporary directory (sockets, stack logs, ptys).
    let own = format!("lightseek-bench-{pid}-");
    let left: Vec<String> = std::fs::read_dir(std::env::temp_dir())
        .expect("temp dir readable")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&own))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
