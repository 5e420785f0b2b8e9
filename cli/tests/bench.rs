//! `lightseek bench --quick` end to end: both files are written, every key is present (or
//! says why it was skipped) and every latency entry's figures are consistent. Targets are
//! reported, not asserted: absolute timings depend on the machine.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::Value;

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("lightseek-bench-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        TempDir(d)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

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

fn skip_reason(v: &Value) -> Option<&str> {
    v.get("skipped").and_then(Value::as_str)
}

fn check_latency(key: &str, v: &Value) {
    if let Some(reason) = skip_reason(v) {
        assert!(!reason.is_empty(), "{key}: empty skip reason");
        return;
    }
    let field = |f: &str| -> f64 {
        let x = v.get(f).and_then(Value::as_f64).unwrap_or_else(|| panic!("{key} lacks {f}: {v}"));
        assert!(x.is_finite() && x >= 0.0, "{key}.{f} = {x}");
        x
    };
    let n = field("n");
    assert!(n >= 1.0, "{key}: no samples");
    let (p50, p90, p99, p999, max) =
        (field("p50_us"), field("p90_us"), field("p99_us"), field("p999_us"), field("max_us"));
    assert!(p50 <= p90 && p90 <= p99 && p99 <= p999 && p999 <= max, "{key}: {v}");
    assert!(p50 > 0.0, "{key}: zero median");
}

fn check_cost(key: &str, v: &Value) {
    if skip_reason(v).is_some() {
        return;
    }
    let rows = v.as_array().unwrap_or_else(|| panic!("{key} is neither a list nor skipped: {v}"));
    let sizes: Vec<u64> = rows.iter().map(|r| r["payload_bytes"].as_u64().unwrap_or(0)).collect();
    assert_eq!(sizes, [48, 64, 72, 1024, 16384, 65536], "{key}");
    for r in rows {
        let ns = r["ns_per_msg"].as_f64().unwrap_or(f64::NAN);
        assert!(ns.is_finite() && ns > 0.0, "{key}: {r}");
    }
}

/// Runs the bench; returns latency.json and the bench's pid.
fn run_quick(dir: &Path) -> (Value, u32) {
    let child = Command::new(env!("CARGO_BIN_EXE_lightseek"))
        .args(["bench", "--quick", "--out"])
        .arg(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("lightseek bench starts");
    let pid = child.id();
    let out = child.wait_with_output().expect("lightseek bench runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(dir.join("latency.json")).expect("latency.json written");
    (serde_json::from_str(&text).expect("latency.json parses"), pid)
}

#[test]
fn quick_run_writes_every_entry_with_consistent_figures() {
    let dir = TempDir::new("quick");
    let (doc, pid) = run_quick(&dir.0);
    for key in LATENCY_KEYS {
        check_latency(key, doc.get(key).unwrap_or_else(|| panic!("latency.json lacks {key}")));
    }
    // Nothing outside this binary is needed for these: they must really have been measured.
    for key in ["ipc.wake.iceoryx2", "ipc.wake.uds", "jitter.100hz", "jitter.1khz.reference"] {
        assert_eq!(skip_reason(&doc[key]), None, "{key} was skipped");
    }
    for key in ["ipc.cost.iceoryx2", "ipc.cost.uds"] {
        check_cost(key, doc.get(key).unwrap_or_else(|| panic!("latency.json lacks {key}")));
    }
    assert!(doc["ipc.cost.iceoryx2"].is_array(), "cost was skipped: {}", doc["ipc.cost.iceoryx2"]);
    let ratio = &doc["ipc.wake.ratio_p99"]["value"];
    assert!(ratio.as_f64().is_some_and(|r| r.is_finite() && r > 0.0), "{ratio}");

    let fp = doc.get("footprint").expect("latency.json lacks footprint");
    let tick = fp["tick"]["ns_per_tick"].as_f64().unwrap_or(f64::NAN);
    assert!(tick.is_finite() && tick > 0.0, "{fp}");
    let procs = &fp["processes"];
    if skip_reason(procs).is_none() {
        let per = procs["per_process"].as_object().expect("per_process");
        for name in ["tb3-sim", "motor-bridge", "sensor-driver", "lightseekd"] {
            let rss = per[name]["peak_rss_kib"].as_f64().unwrap_or(f64::NAN);
            assert!(rss.is_finite() && rss > 0.0, "{name}: {procs}");
        }
    }
    let e2e = doc.get("e2e").expect("latency.json lacks e2e");
    if skip_reason(procs).is_none() {
        // The stack ran, so every sample path must have been followed.
        assert_eq!(skip_reason(e2e), None, "e2e skipped although the stack ran");
        let keys = ["e2e", "e2e.tick_to_written", "e2e.sample_age"]
            .into_iter()
            .map(str::to_owned)
            .chain(E2E_HOPS.iter().map(|h| format!("e2e.hops.{h}")));
        for key in keys {
            let v = doc.get(&key).unwrap_or_else(|| panic!("latency.json lacks {key}"));
            check_latency(&key, v);
            // Each part lies within the whole path's range.
            assert!(v["p50_us"].as_f64() <= e2e["max_us"].as_f64(), "{key}: {v} vs e2e {e2e}");
        }
        // 5 s at the tb3 preset's 50 Hz sensor: about 250 samples, most followed end to end.
        assert!(e2e["n"].as_u64().unwrap_or(0) >= 100, "{e2e}");
        let age_max = doc["e2e.sample_age"]["max_us"].as_f64().unwrap_or(f64::NAN);
        assert!(age_max < 1e6, "a sample was used {age_max} us after it was read");
    }

    let md = std::fs::read_to_string(dir.0.join("latency.md")).expect("latency.md written");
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
