//! The run's metadata and the markdown rendering of latency.json.

use std::fmt::Write as _;

use serde_json::{Value, json};

/// Civil UTC date and time from Unix seconds (Howard Hinnant's days-to-civil algorithm).
pub fn utc_string(unix_s: u64) -> String {
    let days = (unix_s / 86_400) as i64;
    let secs = unix_s % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC", secs / 3600, secs / 60 % 60, secs % 60)
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into())
}

/// The `meta` entry.
pub fn meta(quick: bool, prefix: &str) -> Value {
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    json!({
        "date": utc_string(now),
        "command": if quick { "lightseek bench --quick" } else { "lightseek bench" },
        "quick": quick,
        "cpu": cpu_model(),
        "cpus": super::os::cpu_count(),
        "kernel": std::fs::read_to_string("/proc/sys/kernel/osrelease").map(|s| s.trim().to_owned()).unwrap_or_default(),
        "build": if cfg!(debug_assertions) { "debug" } else { "release" },
        "bus_prefix": prefix,
    })
}

fn num(v: &Value, key: &str) -> String {
    match v.get(key).and_then(Value::as_f64) {
        Some(x) if x.abs() >= 100.0 => format!("{x:.0}"),
        Some(x) if x.abs() >= 10.0 => format!("{x:.1}"),
        Some(x) => format!("{x:.2}"),
        None => "-".into(),
    }
}

fn skip_reason(v: &Value) -> Option<&str> {
    v.get("skipped").and_then(Value::as_str)
}

fn latency_rows(out: &mut String, doc: &Value, keys: &[String], note_key: Option<&str>) {
    let _ = writeln!(out, "| entry | n | p50 us | p90 us | p99 us | p99.9 us | max us | note |");
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for k in keys {
        let v = &doc[k.as_str()];
        if let Some(reason) = skip_reason(v) {
            let _ = writeln!(out, "| `{k}` | skipped: {reason} ||||||");
            continue;
        }
        let note = note_key
            .and_then(|n| v.get(n))
            .and_then(Value::as_f64)
            .map_or(String::new(), |r| format!("p99 / reference = {r:.2}"));
        let _ = writeln!(
            out,
            "| `{k}` | {} | {} | {} | {} | {} | {} | {note} |",
            v.get("n").and_then(Value::as_u64).unwrap_or(0),
            num(v, "p50_us"),
            num(v, "p90_us"),
            num(v, "p99_us"),
            num(v, "p999_us"),
            num(v, "max_us"),
        );
    }
}

/// latency.md: one table per section.
pub fn markdown(doc: &Value) -> String {
    let mut out = String::new();
    let meta = &doc["meta"];
    let s = |k: &str| meta.get(k).map_or(String::new(), |v| v.as_str().map_or(v.to_string(), str::to_owned));
    let _ = writeln!(out, "# lightseek bench\n");
    let _ = writeln!(
        out,
        "`{}` on {} ({} CPUs), kernel {}, {} build, {}.\n",
        s("command"),
        s("cpu"),
        s("cpus"),
        s("kernel"),
        s("build"),
        s("date")
    );

    let _ = writeln!(out, "## IPC wake-up, one way between two processes, 1 kHz (and 100 Hz)\n");
    let wake_keys: Vec<String> =
        ["ipc.wake.iceoryx2", "ipc.wake.uds", "ipc.wake.iceoryx2.100hz", "ipc.wake.uds.100hz"].map(String::from).into();
    let present: Vec<String> = wake_keys.into_iter().filter(|k| doc.get(k.as_str()).is_some()).collect();
    latency_rows(&mut out, doc, &present, None);
    let r = &doc["ipc.wake.ratio_p99"];
    match skip_reason(r) {
        Some(reason) => {
            let _ = writeln!(out, "\nRatio skipped: {reason}\n");
        }
        None => {
            let _ = writeln!(out, "\niceoryx2 p99 / socket p99 = {} (target <= 1.5)\n", num(r, "value"));
        }
    }

    let _ = writeln!(out, "## IPC cost per message, reader polling (no wake-up)\n");
    match (doc["ipc.cost.iceoryx2"].as_array(), doc["ipc.cost.uds"].as_array()) {
        (Some(ice), Some(uds)) => {
            let _ = writeln!(out, "| payload | bytes | iceoryx2 ns/msg | socket ns/msg | socket / iceoryx2 |");
            let _ = writeln!(out, "|---|---|---|---|---|");
            for (i, u) in ice.iter().zip(uds) {
                let (a, b) = (i["ns_per_msg"].as_f64().unwrap_or(0.0), u["ns_per_msg"].as_f64().unwrap_or(0.0));
                let ratio = if a > 0.0 { format!("{:.1}", b / a) } else { "-".into() };
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {ratio} |",
                    i["payload"].as_str().unwrap_or("?"),
                    i["payload_bytes"],
                    num(i, "ns_per_msg"),
                    num(u, "ns_per_msg")
                );
            }
            if let Some(m) = doc["ipc.cost.ratio"].get("method").and_then(Value::as_str) {
                let _ = writeln!(out, "\nMethod: {m}.\n");
            }
        }
        _ => {
            let _ = writeln!(out, "Skipped: {}\n", skip_reason(&doc["ipc.cost.iceoryx2"]).unwrap_or("no data"));
        }
    }

    let _ = writeln!(out, "## Loop jitter: tick start minus absolute deadline\n");
    let mut keys = Vec::new();
    for rate in ["100hz", "1khz"] {
        for variant in ["", ".fifo", ".loaded"] {
            keys.push(format!("jitter.{rate}{variant}"));
            keys.push(format!("jitter.{rate}{variant}.reference"));
        }
    }
    latency_rows(&mut out, doc, &keys, Some("ratio_p99_vs_reference"));
    let _ = writeln!(
        out,
        "\n`jitter.*`: sleep_until_ns, receive_latest, ESC + GEKF step, send (lightseekd's loop); \
         `*.reference`: the bare sleep on the same schedule, alternating rounds. Target: p99 within 1.2x.\n"
    );

    let _ = writeln!(out, "## Footprint\n");
    let fp = &doc["footprint"];
    let tick = &fp["tick"];
    match skip_reason(tick) {
        Some(reason) => {
            let _ = writeln!(out, "Tick cost skipped: {reason}\n");
        }
        None => {
            let _ = writeln!(
                out,
                "Controller tick (Esc::step with a GEKF update): {} ns CPU per tick ({} ns wall), n = {}.\n",
                num(tick, "ns_per_tick"),
                num(tick, "wall_ns_per_tick"),
                tick["n"]
            );
        }
    }
    let procs = &fp["processes"];
    match (skip_reason(procs), procs.get("per_process").and_then(Value::as_object)) {
        (Some(reason), _) => {
            let _ = writeln!(out, "Processes skipped: {reason}\n");
        }
        (None, Some(per)) => {
            let _ = writeln!(out, "Whole stack against tb3-sim for {} s:\n", num(procs, "duration_s"));
            let _ = writeln!(out, "| process | CPU % of one core | peak RSS MB |");
            let _ = writeln!(out, "|---|---|---|");
            for (name, v) in per {
                let _ = writeln!(out, "| {name} | {} | {} |", num(v, "cpu_percent"), num(v, "peak_rss_mb"));
            }
            out.push('\n');
        }
        (None, None) => {}
    }

    let _ = writeln!(out, "## End to end\n");
    match skip_reason(&doc["e2e"]) {
        Some(reason) => {
            let _ = writeln!(out, "Skipped: {reason}");
        }
        None => {
            let mut keys: Vec<String> = vec!["e2e".into(), "e2e.tick_to_written".into(), "e2e.sample_age".into()];
            keys.extend(super::e2e::HOPS.iter().map(|(name, _)| format!("e2e.hops.{name}")));
            latency_rows(&mut out, doc, &keys, None);
            let tick = &doc["e2e.tick_to_written"];
            let age = &doc["e2e.sample_age"];
            let met = |v: &Value| match v.get("met").and_then(Value::as_bool) {
                Some(true) => "met",
                Some(false) => "missed",
                None => "-",
            };
            let _ = writeln!(
                out,
                "\nTick start to bytes written: p99 {} us (target <= {} us: {}). Sample age at use: max {} us \
                 (bound: one loop period + one sensor period = {} us: {}).",
                num(tick, "p99_us"),
                num(tick, "target_p99_us"),
                met(tick),
                num(age, "max_us"),
                num(age, "bound_us"),
                met(age)
            );
            if tick.get("wake_floor_uds_100hz_p99_us").is_some() {
                let _ = writeln!(
                    out,
                    "\nThe machine's floor for the hop that wakes the bridge: a Unix socket wake-up at 100 Hz, \
                     p99 {} us (`ipc.wake.uds.100hz`).",
                    num(tick, "wake_floor_uds_100hz_p99_us")
                );
            }
            let _ = writeln!(out, "\n`e2e`: {}.", doc["e2e"].get("what").and_then(Value::as_str).unwrap_or(""));
            for (name, what) in super::e2e::HOPS {
                let _ = writeln!(out, "`e2e.hops.{name}`: {what}.");
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates() {
        assert_eq!(utc_string(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc_string(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc_string(1_700_000_000), "2023-11-14 22:13:20 UTC");
    }

    #[test]
    fn markdown_shows_figures_and_skips() {
        let doc = json!({
            "meta": { "command": "lightseek bench", "cpus": 2 },
            "ipc.wake.iceoryx2": { "n": 10, "p50_us": 12.5, "p90_us": 20.0, "p99_us": 40.0, "p999_us": 50.0, "max_us": 60.0 },
            "ipc.wake.uds": { "skipped": "no sockets" },
            "ipc.wake.ratio_p99": { "skipped": "no sockets" },
            "footprint": { "tick": { "ns_per_tick": 550.0, "wall_ns_per_tick": 600.0, "n": 5 }, "processes": { "skipped": "tb3-sim missing" } },
            "e2e": { "skipped": "later" },
        });
        let md = markdown(&doc);
        assert!(md.contains("| `ipc.wake.iceoryx2` | 10 | 12.5 | 20.0 | 40.0 | 50.0 | 60.0 |"), "{md}");
        assert!(md.contains("`ipc.wake.uds` | skipped: no sockets"), "{md}");
        assert!(md.contains("Processes skipped: tb3-sim missing"), "{md}");
        assert!(md.contains("550 ns CPU per tick"), "{md}");
    }
}
