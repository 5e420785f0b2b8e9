//! `fleet-link status`: the fleet as any machine on the network sees it (a laptop, another
//! robot). It joins the Zenoh network over the given endpoints, listens for `--window-s`
//! seconds to every robot's fleet message and liveliness token, prints one row per robot
//! and exits. It declares no publisher and no token: watching changes nothing.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use clap::Parser;
use lightseek_bus::payload::OperatingMode;
use lightseek_fleet::FleetMessage;
use lightseek_fleet::key::{ALIVE_SELECTOR, KeyKind, STATE_SELECTOR, parse_key};
use lightseek_fleet::wire::flags;
use zenoh::Wait;
use zenoh::handlers::RingChannel;
use zenoh::sample::SampleKind;

use lightseek_fleet::config::{ZenohMode, ZenohSection};

use crate::net::zenoh_config;
use crate::process::FileConfig;

/// Shows every robot of the fleet: id, liveliness, age, mode, position, bound, light.
#[derive(Debug, Parser)]
#[command(name = "fleet-link status", version)]
pub struct StatusCli {
    /// Endpoints to connect to (a robot's or the router's listen endpoint; repeat the flag).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Endpoints to listen on, for robots that connect to this machine (repeat the flag).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// How long to listen.
    #[arg(long, default_value_t = 2.0, value_name = "SECONDS")]
    pub window_s: f64,
    /// A link config file whose `[zenoh]` section (TLS, config file, mode) to use; the flags
    /// replace its endpoints.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// What was seen of one robot.
#[derive(Debug, Clone, Default)]
struct Seen {
    last: Option<FleetMessage>,
    messages: u64,
    refused: u64,
    alive: Option<bool>,
}

fn unix_now_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// Runs the status tool; returns the process's exit code (0: printed, 2: bad arguments or
/// config, 5: the network could not be joined).
pub fn main(args: impl IntoIterator<Item = String>) -> u8 {
    let cli = match StatusCli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // --help and --version print and succeed; anything else is a usage error.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _printed = e.print();
            return code;
        }
    };
    let mut z = match &cli.config {
        Some(p) => match lightseek_runtime::config::load_config::<FileConfig>(Some(p)) {
            Ok(FileConfig(c)) => c.zenoh,
            Err(e) => {
                eprintln!("fleet-link status: {e}");
                return 2;
            }
        },
        None => ZenohSection { listen: Vec::new(), ..ZenohSection::default() },
    };
    if !cli.connect.is_empty() {
        z.connect = cli.connect.clone();
    }
    if !cli.listen.is_empty() || cli.config.is_none() {
        z.listen = cli.listen.clone();
    }
    if !(cli.window_s.is_finite() && cli.window_s > 0.0 && cli.window_s <= 3600.0) {
        eprintln!("fleet-link status: --window-s {} must be in (0, 3600]", cli.window_s);
        return 2;
    }
    if z.connect.is_empty() && z.listen.is_empty() && !z.multicast_scouting {
        eprintln!("fleet-link status: give --connect (a robot's endpoint, e.g. tcp/192.168.1.12:7447) or --listen");
        return 2;
    }
    if z.mode == ZenohMode::Client && z.connect.is_empty() {
        eprintln!("fleet-link status: client mode needs --connect with the router's endpoint");
        return 2;
    }
    match watch(&z, Duration::from_secs_f64(cli.window_s)) {
        Ok(seen) => {
            print!("{}", table(&seen, unix_now_ns()));
            0
        }
        Err(e) => {
            eprintln!("fleet-link status: {e}");
            5
        }
    }
}

fn watch(z: &ZenohSection, window: Duration) -> Result<BTreeMap<u16, Seen>, String> {
    let config = zenoh_config(z).map_err(|e| e.to_string())?;
    let session = zenoh::open(config).wait().map_err(|e| format!("zenoh session: {e}"))?;
    let states = session
        .declare_subscriber(STATE_SELECTOR)
        .with(RingChannel::new(1024))
        .wait()
        .map_err(|e| format!("zenoh subscriber: {e}"))?;
    let alive = session
        .liveliness()
        .declare_subscriber(ALIVE_SELECTOR)
        .history(true)
        .with(RingChannel::new(256))
        .wait()
        .map_err(|e| format!("zenoh liveliness subscriber: {e}"))?;
    let mut seen: BTreeMap<u16, Seen> = BTreeMap::new();
    let end = Instant::now() + window;
    while let Ok(Some(s)) = states.recv_deadline(end) {
        let Some((id, KeyKind::State)) = parse_key(s.key_expr().as_str()) else { continue };
        let entry = seen.entry(id).or_default();
        match FleetMessage::decode(&s.payload().to_bytes()) {
            Ok(m) if m.robot_id == id => {
                entry.messages += 1;
                entry.last = Some(m);
            }
            _ => entry.refused += 1,
        }
    }
    while let Ok(Some(s)) = alive.try_recv() {
        if let Some((id, KeyKind::Alive)) = parse_key(s.key_expr().as_str()) {
            seen.entry(id).or_default().alive = Some(s.kind() == SampleKind::Put);
        }
    }
    Ok(seen)
}

fn flag_names(f: u8) -> String {
    let mut names = Vec::new();
    for (bit, name) in [
        (flags::SOURCE_FOUND, "found"),
        (flags::STALE_INPUT, "stale"),
        (flags::POSITION_VALID, "pos"),
        (flags::ESTIMATE_VALID, "est"),
    ] {
        if f & bit != 0 {
            names.push(name);
        }
    }
    if names.is_empty() { "-".to_owned() } else { names.join(",") }
}

/// The printed table, one row per robot seen (by message or token), by id.
fn table(seen: &BTreeMap<u16, Seen>, now_unix_ns: u64) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _w = writeln!(
        out,
        "{:>5} {:>5} {:>7} {:>8} {:>15} {:>8} {:>8} {:>7} {:>9} {:>6} {:>5} {:>7}",
        "robot", "alive", "age_ms", "mode", "flags", "x_m", "y_m", "bound_m", "light_lx", "|g|", "msgs", "refused"
    );
    for (id, s) in seen {
        let alive = match s.alive {
            Some(true) => "yes",
            Some(false) => "gone",
            None => "?",
        };
        match &s.last {
            Some(m) => {
                let age_ms = now_unix_ns.saturating_sub(m.t_unix_ns) / 1_000_000;
                let mode = OperatingMode::name_of(u32::from(m.mode));
                let g = f64::from(m.grad_x).hypot(f64::from(m.grad_y));
                let _w = writeln!(
                    out,
                    "{id:>5} {alive:>5} {age_ms:>7} {mode:>8} {:>15} {:>8.3} {:>8.3} {:>7.3} {:>9.1} {g:>6.3} {:>5} {:>7}",
                    flag_names(m.flags),
                    m.x_m,
                    m.y_m,
                    m.pos_bound_m,
                    m.light,
                    s.messages,
                    s.refused
                );
            }
            None => {
                let _w = writeln!(
                    out,
                    "{id:>5} {alive:>5} {:>7} {:>8} {:>15} {:>8} {:>8} {:>7} {:>9} {:>6} {:>5} {:>7}",
                    "-", "-", "-", "-", "-", "-", "-", "-", 0, s.refused
                );
            }
        }
    }
    if seen.is_empty() {
        out.push_str("no robot seen\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_shows_each_robot_once_and_names_what_it_lacks() {
        let mut seen = BTreeMap::new();
        let m = FleetMessage {
            robot_id: 2,
            mode: 2,
            flags: flags::POSITION_VALID | flags::ESTIMATE_VALID,
            seq: 9,
            boot: 1,
            t_unix_ns: 10_000_000_000,
            x_m: 2.5,
            y_m: 0.5,
            heading_rad: 3.1,
            pos_bound_m: 0.03,
            light: 180.0,
            grad_x: -0.3,
            grad_y: 0.4,
            p_xx: 0.01,
            p_xy: 0.0,
            p_yy: 0.01,
        };
        seen.insert(2, Seen { last: Some(m), messages: 20, refused: 0, alive: Some(true) });
        seen.insert(3, Seen { last: None, messages: 0, refused: 1, alive: Some(false) });
        let t = table(&seen, 10_040_000_000);
        let rows: Vec<&str> = t.lines().collect();
        assert_eq!(rows.len(), 3, "{t}");
        let r2: Vec<&str> = rows[1].split_whitespace().collect();
        assert_eq!(
            r2,
            ["2", "yes", "40", "seeking", "pos,est", "2.500", "0.500", "0.030", "180.0", "0.500", "20", "0"]
        );
        let r3: Vec<&str> = rows[2].split_whitespace().collect();
        assert_eq!(&r3[..2], ["3", "gone"]);
        assert_eq!(table(&BTreeMap::new(), 0).lines().last(), Some("no robot seen"));
    }
}
