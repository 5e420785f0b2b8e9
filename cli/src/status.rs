//! `lightseek status`: the live bus at a glance, for checking a running robot.
//!
//! It first looks for the stack: when none runs under the prefix it was given it says so and
//! lists the prefixes that have live processes (with only one live stack and no `--prefix`
//! given, it shows that one). A process whose health has been silent for
//! [`HEALTH_SILENCE_NS`] is reported as failed. When the bus belongs to another user
//! (iceoryx2 services open only for their owner), it names that user and the `sudo -u`
//! command instead of iceoryx2's bare error. The daemon's operating mode (docs/operating.md)
//! is shown under the topics.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use anyhow::Result;
use lightseek_bus::iceoryx2::config::Config;
use lightseek_bus::iceoryx2::node::NodeState;
use lightseek_bus::iceoryx2::prelude::{CallbackProgression, Service as _, SignalHandlingMode};
use lightseek_bus::iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;
use lightseek_bus::payload::{counters, fault};
use lightseek_bus::{
    EscTelemetry, Health, HealthState, LightSample, ModeState, OperatingMode, ProcessKind, ServiceNames, Topic,
    TopicSubscriber, WheelCommand, WheelState, create_node,
};
use lightseek_runtime::clock::monotonic_ns;

use lightseek_bus::payload::HEALTH_SILENCE_NS;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Bus prefix of the stack to look at [default: lightseek, or the only live stack].
    #[arg(long)]
    prefix: Option<lightseek_bus::BusPrefix>,
    /// How long to listen before reporting [s].
    #[arg(long, default_value_t = 2.0)]
    window: f64,
    /// Keep reporting, once per window, until Ctrl-C.
    #[arg(long)]
    watch: bool,
}

/// What one topic did during the window.
#[derive(Debug, Default, Clone, Copy)]
struct TopicStats {
    count: u64,
    last_t_ns: u64,
}

impl TopicStats {
    fn line(&self, name: &str, window_s: f64, now_ns: u64, extra: &str) -> String {
        if self.count == 0 {
            return format!("  {name:<12} {:>8}  {:>10}  {extra}", "silent", "-");
        }
        let age_ms = now_ns.saturating_sub(self.last_t_ns) as f64 * 1e-6;
        format!("  {name:<12} {:>6.1} Hz  {:>7.1} ms  {extra}", self.count as f64 / window_s, age_ms)
    }
}

/// Takes everything queued; counts only samples stamped at or after `since_ns` (a subscriber's
/// buffer may still hold older ones when the window starts).
fn drain<T: Topic + Copy>(
    sub: &TopicSubscriber<T>,
    stats: &mut TopicStats,
    since_ns: u64,
    t_ns: impl Fn(&T) -> u64,
) -> Result<Option<T>> {
    let mut last = None;
    while let Some(v) = sub.receive()? {
        if t_ns(&v) >= since_ns {
            stats.count += 1;
        }
        stats.last_t_ns = t_ns(&v);
        last = Some(v);
    }
    Ok(last)
}

/// `(prefix, process segment)` of every health service with a live node on it, sorted.
fn live_health(config: &Config) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    let listed = lightseek_bus::Ipc::list(config, |service| {
        let name = service.static_details.name().as_str();
        let alive =
            service.dynamic_details.as_ref().is_some_and(|d| d.nodes.iter().any(|n| matches!(n, NodeState::Alive(_))));
        if matches!(service.static_details.messaging_pattern(), StaticPattern::PublishSubscribe(_))
            && alive
            && let Some((prefix, process)) = name.rsplit_once("/health/")
            && ProcessKind::ALL.iter().any(|k| k.service_segment() == process)
        {
            out.push((prefix.to_owned(), process.to_owned()));
        }
        CallbackProgression::Continue
    });
    if listed.is_err() {
        return Vec::new();
    }
    out.sort();
    out.dedup();
    out
}

pub(crate) fn run(args: &Args) -> Result<()> {
    anyhow::ensure!(args.window.is_finite() && args.window > 0.0, "--window must be > 0 s");
    let node = create_node("lightseek-status", SignalHandlingMode::HandleTerminationRequests)
        .map_err(crate::bus_owner::node_error)?;
    let health_services = live_health(node.config());
    let mut live: Vec<String> = health_services.iter().map(|(p, _)| p.clone()).collect();
    live.dedup();
    let prefix = match (&args.prefix, live.as_slice()) {
        (Some(p), _) if live.iter().any(|l| l == p.as_str()) => p.to_string(),
        (None, _) if live.iter().any(|p| p == lightseek_bus::DEFAULT_PREFIX) => {
            lightseek_bus::DEFAULT_PREFIX.to_owned()
        }
        (None, [only]) => {
            println!(
                "no stack under the default prefix `{}`; showing the only live one, `{only}`",
                lightseek_bus::DEFAULT_PREFIX
            );
            only.clone()
        }
        (given, _) => {
            let p = given.as_ref().map_or(lightseek_bus::DEFAULT_PREFIX, lightseek_bus::BusPrefix::as_str);
            let mut msg = format!("no lightseek stack runs under prefix `{p}`");
            if live.is_empty() {
                msg.push_str("; no live stack on this bus (as this user)");
            } else {
                msg.push_str("; live stacks:");
                for l in &live {
                    msg.push_str(&format!("\n  {l:<32} lightseek status --prefix {l}"));
                }
            }
            anyhow::bail!(msg);
        }
    };
    let names = ServiceNames::new(&prefix)?;
    let light = TopicSubscriber::open(&node, names.light())?;
    let cmd = TopicSubscriber::open(&node, names.wheel_cmd())?;
    let state = TopicSubscriber::open(&node, names.wheel_state())?;
    let tel = TopicSubscriber::open(&node, names.telemetry())?;
    let mode = TopicSubscriber::open(&node, names.mode())?;
    let mut last_mode: Option<ModeState> = None;
    let health: Vec<(ProcessKind, TopicSubscriber<Health>)> = ProcessKind::ALL
        .into_iter()
        .map(|k| TopicSubscriber::open(&node, names.health(k)).map(|s| (k, s)))
        .collect::<Result<_, _>>()?;
    loop {
        let mut s = [TopicStats::default(); 4];
        let (mut last_light, mut last_cmd, mut last_state, mut last_tel) = (None, None, None, None);
        let mut last_health: Vec<Option<Health>> = vec![None; health.len()];
        let since = monotonic_ns();
        let end = Instant::now() + Duration::from_secs_f64(args.window);
        while Instant::now() < end {
            last_light = drain(&light, &mut s[0], since, |v: &LightSample| v.t_read_ns)?.or(last_light);
            last_cmd = drain(&cmd, &mut s[1], since, |v: &WheelCommand| v.t_ns)?.or(last_cmd);
            last_state = drain(&state, &mut s[2], since, |v: &WheelState| v.t_ns)?.or(last_state);
            last_tel = drain(&tel, &mut s[3], since, |v: &EscTelemetry| v.t_ns)?.or(last_tel);
            while let Some(m) = mode.receive()? {
                last_mode = Some(m);
            }
            for (i, (_, sub)) in health.iter().enumerate() {
                while let Some(h) = sub.receive()? {
                    last_health[i] = Some(h);
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        let now = monotonic_ns();
        let mut out = String::new();
        writeln!(out, "lightseek status, prefix `{prefix}`, over {:.1} s:", args.window)?;
        writeln!(out, "  {:<12} {:>9}  {:>10}", "topic", "rate", "age")?;
        let light_extra = last_light.map_or(String::new(), |l| format!("value {:.2}, flags {:?}", l.value, l.flags));
        writeln!(out, "{}", s[0].line("light", args.window, now, &light_extra))?;
        let cmd_extra = last_cmd.map_or(String::new(), |c| {
            format!("v {:+.3} m/s, w {:+.3} rad/s, {:?}", c.linear_mps, c.angular_radps, c.flags)
        });
        writeln!(out, "{}", s[1].line("wheel_cmd", args.window, now, &cmd_extra))?;
        let state_extra =
            last_state.map_or(String::new(), |w| format!("ticks {}/{}, {:?}", w.left_ticks, w.right_ticks, w.flags));
        writeln!(out, "{}", s[2].line("wheel_state", args.window, now, &state_extra))?;
        let tel_extra = last_tel.map_or(String::new(), |t| {
            format!(
                "{}; a ({:.3}, {:.3}), overruns {}, tick {} ns",
                crate::found::status_text(&t),
                t.a_x,
                t.a_y,
                t.overruns,
                t.tick_cost_ns
            )
        });
        let tel_extra = match last_mode.and_then(|m| m.operating_mode()) {
            Some(m @ (OperatingMode::Paused | OperatingMode::Manual)) if s[3].count == 0 => {
                format!("none while {}: the controller does not run", m.name())
            }
            _ => tel_extra,
        };
        writeln!(out, "{}", s[3].line("telemetry", args.window, now, &tel_extra))?;
        match last_mode {
            Some(m) => writeln!(out, "  mode         {}", crate::seek::mode_line(&m, now))?,
            None => writeln!(out, "  mode         no mode record (lightseekd not running under this prefix)")?,
        }
        writeln!(out, "  processes:")?;
        for ((kind, _), h) in health.iter().zip(&last_health) {
            match h {
                None if health_services.iter().any(|(p, k)| *p == prefix && k == kind.service_segment())
                    && args.window * 1e9 >= HEALTH_SILENCE_NS as f64 =>
                {
                    writeln!(
                        out,
                        "    {:<14} FAILED    no health for {:.1} s (hung or gone)",
                        kind.service_segment(),
                        args.window
                    )?
                }
                None => writeln!(out, "    {:<14} no health message", kind.service_segment())?,
                Some(h) if now.saturating_sub(h.t_ns) >= HEALTH_SILENCE_NS => writeln!(
                    out,
                    "    {:<14} FAILED    no health for {:.1} s (hung or gone; last state {})",
                    kind.service_segment(),
                    now.saturating_sub(h.t_ns) as f64 * 1e-9,
                    HealthState::from_code(h.state).map_or("?".to_owned(), |s| format!("{s:?}"))
                )?,
                Some(h) => {
                    let state = HealthState::from_code(h.state).map_or("?".to_owned(), |s| format!("{s:?}"));
                    let names = counters::names(*kind);
                    let cs: Vec<String> = names
                        .iter()
                        .zip(h.counters)
                        .filter(|(_, v)| *v != 0)
                        .map(|(n, v)| format!("{n}={v}"))
                        .collect();
                    writeln!(
                        out,
                        "    {:<14} {state:<9} fault {:<20} age {:>6.0} ms  {}",
                        kind.service_segment(),
                        fault::name(h.fault),
                        now.saturating_sub(h.t_ns) as f64 * 1e-6,
                        cs.join(" ")
                    )?;
                }
            }
        }
        print!("{out}");
        if !args.watch {
            return Ok(());
        }
    }
}
