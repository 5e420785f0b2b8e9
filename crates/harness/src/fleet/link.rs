//! The fleet link in virtual time: one more participant per robot in the fleet's agenda. Each
//! runs [`lightseek_fleet::LinkCore`], the code the real link process runs, against its
//! robot's in-memory bus (it reads `estimate` and `mode`, publishes `fleet_peer`) and sends
//! its fleet message at 10 Hz to every other robot through a simulated network: each copy
//! is lost with a seeded probability or delivered after a seeded latency, and a link cut
//! (1 s, 10 s or for good, from a time the seed draws) drops everything sent or due while it
//! lasts. Same seed, same bytes.

use lightseek_bus::{GradientEstimate, ModeState};
use lightseek_fleet::wire::MESSAGE_LEN;
use lightseek_fleet::{LinkCore, LinkParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::mem_bus::MemSubscriber;
use crate::stack_bus::SharedBus;

/// The period of the fleet messages.
pub const MESSAGE_PERIOD_NS: u64 = 100_000_000;
/// This host's realtime minus monotonic in the simulation (one clock for every robot: NTP
/// perfect).
pub const UNIX_MINUS_MONO_NS: i64 = 1_800_000_000_000_000_000;

/// The network between the robots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkOptions {
    /// One-way latency, uniform in `[min, max]`.
    pub latency_min_ns: u64,
    /// See `latency_min_ns`.
    pub latency_max_ns: u64,
    /// Probability that one copy of a message is lost.
    pub loss: f64,
    /// A cut of the whole network, if any.
    pub cut: Option<LinkCut>,
    /// The network's seed (latencies, losses).
    pub seed: u64,
}

impl LinkOptions {
    /// Wi-Fi on a quiet channel: 5-30 ms, 2 % loss, no cut.
    pub fn wifi(seed: u64) -> Self {
        LinkOptions { latency_min_ns: 5_000_000, latency_max_ns: 30_000_000, loss: 0.02, cut: None, seed }
    }
}

/// The network gone from `from_ns` for `for_ns` (`None`: for good).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkCut {
    /// When it goes (virtual time).
    pub from_ns: u64,
    /// How long; `None`: it never comes back.
    pub for_ns: Option<u64>,
}

impl LinkCut {
    /// A cut of `for_ns` at a time drawn from `seed`, uniform in `[earliest_ns, latest_ns]`.
    pub fn drawn(seed: u64, earliest_ns: u64, latest_ns: u64, for_ns: Option<u64>) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6375_7421);
        LinkCut { from_ns: rng.random_range(earliest_ns..=latest_ns.max(earliest_ns)), for_ns }
    }

    /// True while the network is down at `t_ns`.
    pub fn is_down(&self, t_ns: u64) -> bool {
        t_ns >= self.from_ns && self.for_ns.is_none_or(|d| t_ns < self.from_ns + d)
    }
}

/// One message on its way.
#[derive(Debug, Clone, Copy)]
struct InFlight {
    at_ns: u64,
    /// Order of sending, so equal times deliver in a fixed order.
    n: u64,
    to: usize,
    from_id: u16,
    bytes: [u8; MESSAGE_LEN],
}

/// One robot's link process.
#[derive(Debug)]
pub struct RobotLink {
    core: LinkCore,
    estimate: MemSubscriber<GradientEstimate>,
    mode: MemSubscriber<ModeState>,
    next_send_ns: u64,
}

impl RobotLink {
    /// The link core.
    pub fn core(&self) -> &LinkCore {
        &self.core
    }
}

/// Every robot's link and the network between them.
#[derive(Debug)]
pub struct Network {
    links: Vec<RobotLink>,
    options: LinkOptions,
    rng: ChaCha8Rng,
    in_flight: Vec<InFlight>,
    sent: u64,
    /// Copies lost to the loss draw, and to the cut.
    lost: u64,
    cut_dropped: u64,
    delivered: u64,
}

impl Network {
    /// A link per robot (`params` and `bus` in the fleet's order), each first sending at
    /// `start_ns` plus a seeded phase within one period.
    pub fn new(params: &[(LinkParams, SharedBus)], options: LinkOptions, start_ns: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let links = params
            .iter()
            .map(|(p, bus)| {
                let mut b = bus.borrow_mut();
                b.fleet_peer.open_publisher();
                let boot = rng.random::<u32>();
                RobotLink {
                    core: LinkCore::new(*p, boot),
                    estimate: b.estimate.subscribe(),
                    mode: b.mode.subscribe(),
                    next_send_ns: start_ns + rng.random_range(0..MESSAGE_PERIOD_NS),
                }
            })
            .collect();
        Network { links, options, rng, in_flight: Vec::new(), sent: 0, lost: 0, cut_dropped: 0, delivered: 0 }
    }

    /// The links, in the fleet's order.
    pub fn links(&self) -> &[RobotLink] {
        &self.links
    }

    /// Copies sent, lost (drawn), dropped by the cut, delivered and accepted or not.
    pub fn counts(&self) -> (u64, u64, u64, u64) {
        (self.sent, self.lost, self.cut_dropped, self.delivered)
    }

    /// When link `i` next has something to do.
    pub fn next_ns(&self, i: usize) -> Option<u64> {
        let link = self.links.get(i)?;
        let due = self.in_flight.iter().filter(|m| m.to == i).map(|m| m.at_ns).min();
        Some(due.map_or(link.next_send_ns, |d| d.min(link.next_send_ns)))
    }

    /// Link `i`'s poll at `now_ns` on its robot's `bus`: the daemon's newest records in,
    /// the messages due delivered (accepted ones published on `fleet_peer`), its own message
    /// out when due.
    pub fn poll(&mut self, i: usize, now_ns: u64, bus: &SharedBus) {
        let Some(link) = self.links.get_mut(i) else { return };
        {
            let mut b = bus.borrow_mut();
            while let Some(e) = b.estimate.receive(link.estimate, now_ns) {
                link.core.on_estimate(&e);
            }
            while let Some(m) = b.mode.receive(link.mode, now_ns) {
                link.core.on_mode(&m);
            }
        }
        let mut due: Vec<InFlight> = Vec::new();
        self.in_flight.retain(|m| {
            let now = m.to == i && m.at_ns <= now_ns;
            if now {
                due.push(*m);
            }
            !now
        });
        due.sort_by_key(|m| (m.at_ns, m.n));
        for m in due {
            let down = self.options.cut.is_some_and(|c| c.is_down(m.at_ns));
            if down {
                self.cut_dropped += 1;
                continue;
            }
            self.delivered += 1;
            if let Ok(peer) = link.core.receive(m.from_id, &m.bytes, now_ns, UNIX_MINUS_MONO_NS) {
                bus.borrow_mut().fleet_peer.publish(peer, now_ns);
            }
        }
        if now_ns < link.next_send_ns {
            return;
        }
        link.next_send_ns += MESSAGE_PERIOD_NS;
        let Some(msg) = link.core.message(now_ns, UNIX_MINUS_MONO_NS) else { return };
        let bytes = msg.encode();
        let from_id = msg.robot_id;
        for to in (0..self.links.len()).filter(|&j| j != i) {
            self.sent += 1;
            // Every copy draws both, so a cut does not shift the draws of the rest of the run.
            let lost = self.rng.random_bool(self.options.loss.clamp(0.0, 1.0));
            let latency = self.rng.random_range(self.options.latency_min_ns..=self.options.latency_max_ns);
            if self.options.cut.is_some_and(|c| c.is_down(now_ns)) {
                self.cut_dropped += 1;
            } else if lost {
                self.lost += 1;
            } else {
                self.in_flight.push(InFlight { at_ns: now_ns + latency, n: self.sent, to, from_id, bytes });
            }
        }
    }
}
