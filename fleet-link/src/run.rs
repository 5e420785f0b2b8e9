//! The link's loop. One thread; Zenoh's own threads deliver into bounded rings. Each pass
//! takes the daemon's newest records from the bus, sends this robot's message when due
//! (every `link.rate_hz`, and at once when the robot finds the source or changes mode),
//! checks every message of the others that arrived since the last pass and publishes each
//! on `fleet_peer`, then sleeps until the next send or [`POLL_NS`]. Nothing here can stall the daemon: the bus
//! never blocks a publisher, and the daemon never waits for the link.

use std::time::{SystemTime, UNIX_EPOCH};

use lightseek_bus::{EstimateFlags, FleetPeer, ReceiveError};
use lightseek_fleet::{LinkCore, Rejection, WireError};
use lightseek_runtime::clock::{monotonic_ns, sleep_until_ns};
use lightseek_runtime::{Exit, Shutdown, Systemd};
use tracing::{debug, info, warn};

use crate::bus::BusPorts;
use crate::net::{NetPorts, Received};
use lightseek_fleet::config::Valid;

/// Longest the loop sleeps between two looks at the bus and the liveliness ring.
pub const POLL_NS: u64 = 50_000_000;
/// How often the counters go to the log.
pub const REPORT_NS: u64 = 60_000_000_000;

/// This host's CLOCK_REALTIME minus CLOCK_MONOTONIC.
pub fn unix_minus_mono_ns() -> i64 {
    let mono = monotonic_ns();
    let wall = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64);
    wall - mono as i64
}

/// The loop's own counts, beside [`lightseek_fleet::LinkCounters`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunCounters {
    /// Zenoh puts that failed.
    pub put_errors: u64,
    /// Bus receives or sends that failed.
    pub bus_errors: u64,
    /// Accepted peers published on `fleet_peer`.
    pub peers_published: u64,
}

/// Runs until shutdown; returns the exit code (errors are logged here).
pub fn run(v: &Valid, shutdown: &Shutdown, systemd: &mut Systemd) -> Exit {
    let names = match lightseek_runtime::config::service_names(&v.bus) {
        Ok(n) => n,
        Err(e) => {
            tracing::error!("bus: {e}");
            return Exit::Config;
        }
    };
    let bus = match BusPorts::open(&names) {
        Ok(b) => b,
        Err(e) => {
            tracing::error!("bus: {e}");
            return Exit::Bus;
        }
    };
    let net = match NetPorts::open(&v.zenoh, v.params.robot_id) {
        Ok(n) => n,
        Err(e) => {
            tracing::error!("{e}");
            return Exit::Fault;
        }
    };
    // Non-zero and random per start, so a peer tells this restart from lost messages.
    let boot = rand::random::<u32>() | 1;
    let mut link = LinkCore::new(v.params, boot);
    info!(
        robot = v.params.robot_id,
        boot,
        listen = ?v.zenoh.listen,
        connect = ?v.zenoh.connect,
        "fleet link up on bus prefix {}",
        v.bus.as_str()
    );
    systemd.ready();
    let mut counts = RunCounters::default();
    let mut next_send_ns = monotonic_ns();
    let mut next_report_ns = next_send_ns + REPORT_NS;
    let mut last_said: Option<(bool, u8)> = None;
    let mut bus_warned = false;
    while !shutdown.requested() {
        let mut bus_error = false;
        let drained = [
            ("estimate", drain(|| bus.estimate(), |e| link.on_estimate(&e))),
            ("mode", drain(|| bus.mode(), |m| link.on_mode(&m))),
        ];
        for (topic, result) in drained {
            if let Err(e) = result {
                bus_error = true;
                if !bus_warned {
                    warn!("bus: {topic}: {e}");
                }
            }
        }
        let now_ns = monotonic_ns();
        let offset = unix_minus_mono_ns();
        let said = link_state(&link);
        if now_ns >= next_send_ns || (said.is_some() && said != last_said) {
            if let Some(m) = link.message(now_ns, offset) {
                if let Err(e) = net.put(&m.encode()) {
                    counts.put_errors += 1;
                    debug!("zenoh put: {e}");
                }
                last_said = said;
            }
            next_send_ns = next_send_ns.saturating_add(v.period_ns).max(now_ns);
        }
        // Everything that arrived since the last pass, oldest first, then sleep to the next
        // pass: one wake-up per pass instead of one per message (a message waits at most
        // POLL_NS here; it is judged by its own sample time, 1 s at most).
        loop {
            match net.try_state() {
                Ok(Some(r)) => {
                    if let Some(peer) = take(&mut link, &r, now_ns, offset) {
                        match bus.publish_peer(peer) {
                            Ok(_) => counts.peers_published += 1,
                            Err(e) => {
                                bus_error = true;
                                debug!("bus: fleet_peer: {e}");
                            }
                        }
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::error!("zenoh: the state subscription closed: {e}");
                    return Exit::Fault;
                }
            }
        }
        while let Ok(Some((id, alive))) = net.try_alive() {
            if let Some(id) = id {
                link.on_alive(id, alive);
                info!(robot = id, alive, "fleet membership");
            }
        }
        let now_ns = monotonic_ns();
        link.forget(now_ns);
        if bus_error {
            counts.bus_errors += 1;
        }
        bus_warned = bus_error;
        if now_ns >= next_report_ns {
            next_report_ns = now_ns + REPORT_NS;
            info!(link = ?link.counters(), run = ?counts, peers = link.peers().count(), "fleet link counters");
        }
        systemd.keep_alive();
        sleep_until_ns(next_send_ns.min(now_ns + POLL_NS));
    }
    info!(link = ?link.counters(), run = ?counts, "fleet link stopped");
    Exit::Ok
}

/// What makes the link speak at once when it changes: found, and the mode.
fn link_state(link: &LinkCore) -> Option<(bool, u8)> {
    link.last_estimate().map(|e| (e.flags.contains(EstimateFlags::SOURCE_FOUND), link.mode()))
}

/// Takes every record `next` has, oldest first, into `take`; stops at the first error.
fn drain<T>(
    mut next: impl FnMut() -> Result<Option<T>, ReceiveError>,
    mut take: impl FnMut(T),
) -> Result<(), ReceiveError> {
    while let Some(v) = next()? {
        take(v);
    }
    Ok(())
}

/// One received sample through the link's checks, at the pass's clock readings.
fn take(link: &mut LinkCore, r: &Received, now_ns: u64, unix_minus_mono_ns: i64) -> Option<FleetPeer> {
    let result = match (r.key_id, r.bytes()) {
        (None, _) => Err(link.refuse(Rejection::NoRobotKey)),
        (Some(_), None) => Err(link.refuse(Rejection::Wire(WireError::Length { len: r.len }))),
        (Some(id), Some(bytes)) => link.receive(id, bytes, now_ns, unix_minus_mono_ns),
    };
    match result {
        Ok(peer) => Some(peer),
        Err(Rejection::Own) => None,
        Err(e) => {
            debug!("fleet message refused: {e}");
            None
        }
    }
}
