//! The run's metadata and the markdown rendering of latency.json.

use std::fmt::Write as _;

use lightseek_lab_stack::latency_report::{
    E2E_P50_TARGET_US, E2E_P99_TARGET_US, Entry, Latency, LatencyReport, Meta, SAMPLE_AGE_P99_TARGET_US, Summary,
    TICK_TO_WRITTEN_FLOOR_RATIO_MAX,
};

/// Civil UTC date and time from Unix seconds (Howard Hinnant's days-to-civil algorithm).
pub(crate) fn utc_string(unix_s: u64) -> String {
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

/// The `meta` entry (`elapsed_s` is set at the end of the run).
pub(crate) fn meta(quick: bool, prefix: &str) -> Meta {
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    Meta {
        date: utc_string(now),
        command: if quick { "lightseek-lab bench --quick" } else { "lightseek-lab bench" }.to_owned(),
        quick,
        cpu: cpu_model(),
        cpus: super::os::cpu_count(),
        kernel: std::fs::read_to_string("/proc/sys/kernel/osrelease").map(|s| s.trim().to_owned()).unwrap_or_default(),
        build: if cfg!(debug_assertions) { "debug" } else { "release" }.to_owned(),
        bus_prefix: prefix.to_owned(),
        elapsed_s: 0.0,
    }
}

fn num(x: f64) -> String {
    match x {
        x if !x.is_finite() => "-".into(),
        x if x.abs() >= 100.0 => format!("{x:.0}"),
        x if x.abs() >= 10.0 => format!("{x:.1}"),
        x => format!("{x:.2}"),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or("-".into(), num)
}

/// One table row: the key, the figures or why they are missing, and an optional note.
struct Row<'a> {
    key: &'a str,
    figures: Result<&'a Summary, &'a str>,
    note: Option<f64>,
}

fn latency_rows(out: &mut String, rows: &[Row<'_>]) -> std::fmt::Result {
    writeln!(out, "| entry | n | p50 us | p90 us | p99 us | p99.9 us | max us | note |")?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
    for Row { key, figures, note } in rows {
        let s = match figures {
            Err(reason) => {
                writeln!(out, "| `{key}` | skipped: {reason} ||||||")?;
                continue;
            }
            Ok(s) => s,
        };
        let note = note.map_or(String::new(), |r| format!("p99 / reference = {r:.2}"));
        writeln!(
            out,
            "| `{key}` | {} | {} | {} | {} | {} | {} | {note} |",
            s.n,
            num(s.p50_us),
            num(s.p90_us),
            num(s.p99_us),
            num(s.p999_us),
            num(s.max_us),
        )?;
    }
    Ok(())
}

fn summary<I>(e: &Entry<Latency<I>>) -> Result<&Summary, &str> {
    e.as_result().map(|l| &l.summary)
}

/// latency.md: one table per section. (Writing to a String does not fail.)
pub(crate) fn markdown(doc: &LatencyReport) -> Result<String, std::fmt::Error> {
    let mut out = String::new();
    let m = &doc.meta;
    writeln!(out, "# lightseek-lab bench\n")?;
    writeln!(
        out,
        "`{}` on {} ({} CPUs), kernel {}, {} build, {}.\n",
        m.command, m.cpu, m.cpus, m.kernel, m.build, m.date
    )?;

    writeln!(out, "## IPC wake-up, one way between two processes, 1 kHz (and 100 Hz)\n")?;
    let wake: Vec<Row<'_>> = doc.wake().iter().map(|(key, e)| Row { key, figures: summary(e), note: None }).collect();
    latency_rows(&mut out, &wake)?;
    match doc.wake_ratio_p99.as_result() {
        Err(reason) => {
            writeln!(out, "\nRatio skipped: {reason}\n")?;
        }
        Ok(r) => {
            writeln!(out, "\niceoryx2 p99 / socket p99 = {} (target <= 1.5)\n", opt(r.value))?;
        }
    }

    writeln!(out, "## IPC cost per message, reader polling (no wake-up)\n")?;
    match (doc.cost_iceoryx2.as_result(), doc.cost_uds.as_result()) {
        (Ok(ice), Ok(uds)) => {
            writeln!(out, "| payload | bytes | iceoryx2 ns/msg | socket ns/msg | socket / iceoryx2 |")?;
            writeln!(out, "|---|---|---|---|---|")?;
            for (i, u) in ice.iter().zip(uds) {
                let ratio = if i.ns_per_msg > 0.0 { format!("{:.1}", u.ns_per_msg / i.ns_per_msg) } else { "-".into() };
                writeln!(
                    out,
                    "| {} | {} | {} | {} | {ratio} |",
                    i.payload,
                    i.payload_bytes,
                    num(i.ns_per_msg),
                    num(u.ns_per_msg)
                )?;
            }
            if let Some(r) = doc.cost_ratio.measured() {
                writeln!(out, "\nMethod: {}.\n", r.method)?;
            }
        }
        (Err(reason), _) | (_, Err(reason)) => {
            writeln!(out, "Skipped: {reason}\n")?;
        }
    }

    writeln!(out, "## Loop jitter: tick start minus absolute deadline\n")?;
    let mut jitter = Vec::new();
    for p in doc.jitter.pairs() {
        let note = p.daemon.measured().and_then(|l| l.info.ratio_p99_vs_reference);
        jitter.push(Row { key: p.key, figures: summary(p.daemon), note });
        jitter.push(Row { key: p.reference_key, figures: summary(p.reference), note: None });
    }
    latency_rows(&mut out, &jitter)?;
    writeln!(
        out,
        "\n`jitter.*`: sleep_until_ns, receive_latest, ESC + GEKF step, send (lightseekd's loop); \
         `*.reference`: the bare sleep on the same schedule, alternating rounds. Target: p99 within 1.2x.\n"
    )?;

    writeln!(out, "## Footprint\n")?;
    match doc.footprint.tick.as_result() {
        Err(reason) => {
            writeln!(out, "Tick cost skipped: {reason}\n")?;
        }
        Ok(tick) => {
            writeln!(
                out,
                "Controller tick (Esc::step with a GEKF update): {} ns CPU per tick ({} ns wall), n = {}.\n",
                num(tick.ns_per_tick),
                num(tick.wall_ns_per_tick),
                tick.n
            )?;
        }
    }
    match doc.footprint.processes.as_result() {
        Err(reason) => {
            writeln!(out, "Processes skipped: {reason}\n")?;
        }
        Ok(procs) => {
            writeln!(out, "Whole stack against tb3-sim for {} s:\n", num(procs.duration_s))?;
            writeln!(out, "| process | CPU % of one core | peak RSS MB |")?;
            writeln!(out, "|---|---|---|")?;
            for (name, v) in &procs.per_process {
                writeln!(out, "| {name} | {} | {} |", opt(v.cpu_percent), opt(v.peak_rss_mb))?;
            }
            out.push('\n');
        }
    }

    writeln!(out, "## End to end\n")?;
    let e2e = &doc.e2e;
    match e2e.total.as_result() {
        Err(reason) => {
            writeln!(out, "Skipped: {reason}")?;
        }
        Ok(total) => {
            let hops = e2e.hops();
            let mut rows = vec![Row { key: "e2e", figures: Ok(&total.summary), note: None }];
            let missing = Err("not measured");
            let tick = e2e.tick_to_written.as_ref();
            let age = e2e.sample_age.as_ref();
            rows.push(Row {
                key: "e2e.tick_to_written",
                figures: tick.map_or(missing, |t| Ok(&t.summary)),
                note: None,
            });
            rows.push(Row { key: "e2e.sample_age", figures: age.map_or(missing, |a| Ok(&a.summary)), note: None });
            for (key, _, hop) in &hops {
                rows.push(Row { key, figures: hop.map_or(missing, |h| Ok(&h.summary)), note: None });
            }
            if let Some(p) = &e2e.tick_period {
                rows.push(Row { key: "e2e.tick_period", figures: Ok(&p.summary), note: None });
            }
            latency_rows(&mut out, &rows)?;
            let met = |m: Option<bool>| match m {
                Some(true) => "met",
                Some(false) => "missed",
                None => "-",
            };
            writeln!(
                out,
                "\nTick start to bytes written: p99 {} us (target <= {} us: {}). Sample age at use: max {} us \
                 (bound: one loop period + one sensor period = {} us: {}).",
                opt(tick.map(|t| t.summary.p99_us)),
                opt(tick.map(|t| t.info.target_p99_us)),
                met(tick.map(|t| t.info.met)),
                opt(age.map(|a| a.summary.max_us)),
                opt(age.map(|a| a.info.bound_us)),
                met(age.map(|a| a.info.met))
            )?;
            let within = |v: Option<f64>, max: f64| met(v.map(|v| v <= max));
            let ratio = tick.and_then(|t| t.info.ratio_to_wake_floor);
            writeln!(
                out,
                "\nIssue 14 targets: `e2e` p50 {} us (<= {} us: {}), p99 {} us (<= {} us: {}); `e2e.sample_age` p99 \
                 {} us (<= {} us: {}); `e2e.tick_to_written` p99 / `ipc.wake.uds.100hz` p99 = {} (<= {}: {}).",
                num(total.summary.p50_us),
                num(E2E_P50_TARGET_US),
                within(Some(total.summary.p50_us), E2E_P50_TARGET_US),
                num(total.summary.p99_us),
                num(E2E_P99_TARGET_US),
                within(Some(total.summary.p99_us), E2E_P99_TARGET_US),
                opt(age.map(|a| a.summary.p99_us)),
                num(SAMPLE_AGE_P99_TARGET_US),
                within(age.map(|a| a.summary.p99_us), SAMPLE_AGE_P99_TARGET_US),
                opt(ratio),
                num(TICK_TO_WRITTEN_FLOOR_RATIO_MAX),
                within(ratio, TICK_TO_WRITTEN_FLOOR_RATIO_MAX),
            )?;
            if let Some(floor) = tick.and_then(|t| t.info.wake_floor_uds_100hz_p99_us) {
                writeln!(
                    out,
                    "\nThe machine's floor for the hop that wakes the bridge: a Unix socket wake-up at 100 Hz, \
                     p99 {} us (`ipc.wake.uds.100hz`).",
                    num(floor)
                )?;
            }
            writeln!(out, "\n`e2e`: {}.", total.info.what)?;
            for (key, what, _) in &hops {
                writeln!(out, "`{key}`: {what}.")?;
            }
        }
    }
    Ok(out)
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
        let meta = Meta { command: "lightseek-lab bench".into(), cpus: 2, ..Meta::default() };
        let mut doc = LatencyReport::skipped(meta, "later");
        let summary = Summary { n: 10, p50_us: 12.5, p90_us: 20.0, p99_us: 40.0, p999_us: 50.0, max_us: 60.0 };
        let info =
            lightseek_lab_stack::latency_report::Wake { transport: "iceoryx2".into(), rate_hz: 1000.0, sent: 10 };
        doc.wake_iceoryx2 = Entry::Measured(Latency { summary, info });
        doc.wake_uds = Entry::skipped("no sockets");
        doc.wake_ratio_p99 = Entry::skipped("no sockets");
        doc.footprint.tick = Entry::Measured(lightseek_lab_stack::latency_report::TickCost {
            n: 5,
            ns_per_tick: 550.0,
            wall_ns_per_tick: 600.0,
            what: "tick".into(),
        });
        doc.footprint.processes = Entry::skipped("tb3-sim missing");
        let md = markdown(&doc).unwrap();
        assert!(md.contains("| `ipc.wake.iceoryx2` | 10 | 12.5 | 20.0 | 40.0 | 50.0 | 60.0 |"), "{md}");
        assert!(md.contains("`ipc.wake.uds` | skipped: no sockets"), "{md}");
        assert!(md.contains("Processes skipped: tb3-sim missing"), "{md}");
        assert!(md.contains("550 ns CPU per tick"), "{md}");
        assert!(md.contains("## End to end\n\nSkipped: later"), "{md}");
    }
}
