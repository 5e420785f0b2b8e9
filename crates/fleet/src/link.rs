//! The link's logic, with the clock and the network as parameters: this robot's fleet
//! message from its daemon's records, and the other robots' messages checked, tracked and
//! mapped into this robot's controller frame. The fleet-link process and the deterministic
//! harness run this same code (docs/fleet.md, "The link").

use lightseek_msg::{EstimateFlags, FleetPeer, GradientEstimate, ModeState, PeerFlags};
use lightseek_tb3::Pose;

use crate::frame::{DriftBound, SharedFrame};
use crate::wire::{FleetMessage, WireError, flags};

/// Most peers a link tracks at once (its table is fixed: no allocation per message).
pub const MAX_PEERS: usize = 64;

/// What the link is told about its robot and the fleet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkParams {
    /// This robot's id (1-65535).
    pub robot_id: u16,
    /// The measured start of the axle in the shared frame: the controller odometry's origin.
    pub start: Pose,
    /// The light sensor's distance ahead of the axle.
    pub sensor_offset_m: f64,
    /// How well the start position was measured.
    pub start_position_error_m: f64,
    /// How well the start heading was measured.
    pub start_heading_error_rad: f64,
    /// How far the wheels' true radius may be off the nominal, as a fraction.
    pub wheel_radius_error: f64,
    /// Messages (and this robot's own records) older than this are not used.
    pub max_age_ns: u64,
    /// A peer not heard from for this long leaves the table.
    pub forget_after_ns: u64,
}

impl LinkParams {
    /// A TB3 Burger's sensor offset, the fleet defaults (1 s, 5 s) and no error bounds.
    pub fn new(robot_id: u16, start: Pose) -> Self {
        LinkParams {
            robot_id,
            start,
            sensor_offset_m: lightseek_tb3::SENSOR_OFFSET_M,
            start_position_error_m: 0.0,
            start_heading_error_rad: 0.0,
            wheel_radius_error: 0.0,
            max_age_ns: 1_000_000_000,
            forget_after_ns: 5_000_000_000,
        }
    }
}

/// Why a received message was not used. `Copy`, no allocation: the link counts them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Rejection {
    /// Not a valid version-1 message.
    #[error(transparent)]
    Wire(#[from] WireError),
    /// The id in the message is not the one in its key.
    #[error("robot {message} sent on robot {key}'s key")]
    IdMismatch {
        /// The id in the key.
        key: u16,
        /// The id in the message.
        message: u16,
    },
    /// On a key that is not `<root>/<id>/state` for a robot id.
    #[error("a message on a key that names no robot")]
    NoRobotKey,
    /// This robot's own message came back.
    #[error("this robot's own message")]
    Own,
    /// The sample it describes is older than `max_age_ns`.
    #[error("robot {robot}'s message is {age_ms} ms old")]
    Stale {
        /// The sender.
        robot: u16,
        /// Its age.
        age_ms: u64,
    },
    /// Its time stamp is ahead of this host's clock by more than `max_age_ns` (clocks not
    /// synchronised).
    #[error("robot {robot}'s message is {ahead_ms} ms in the future: are the clocks synchronised?")]
    Future {
        /// The sender.
        robot: u16,
        /// How far ahead.
        ahead_ms: u64,
    },
    /// Not newer than the last one from the same link start (a duplicate or reordered).
    #[error("robot {robot}'s message {seq} is not newer than {last}")]
    Old {
        /// The sender.
        robot: u16,
        /// Its sequence number.
        seq: u32,
        /// The last accepted.
        last: u32,
    },
    /// The table is full.
    #[error("more than {MAX_PEERS} peers")]
    Full,
    /// This robot does not know where it is in the shared frame (its daemon restarted), so
    /// a peer cannot be mapped into its frame; the peer is tracked all the same.
    #[error("this robot's shared frame is lost (its daemon restarted): place it again")]
    FrameLost,
}

/// Counts of what the link did with received messages.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkCounters {
    /// Messages accepted and mapped.
    pub accepted: u64,
    /// Invalid bytes or keys ([`Rejection::Wire`], [`Rejection::IdMismatch`], [`Rejection::NoRobotKey`]).
    pub invalid: u64,
    /// Own messages seen.
    pub own: u64,
    /// Too old or too far ahead.
    pub stale: u64,
    /// Duplicates and reordered ones.
    pub old: u64,
    /// Refused for a full table.
    pub full: u64,
    /// Tracked but not mapped (own frame lost).
    pub unmapped: u64,
    /// Peers seen restarting their link (a new `boot`).
    pub peer_restarts: u64,
    /// Messages this robot produced.
    pub sent: u64,
}

/// What the link knows of one peer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peer {
    /// Its id.
    pub id: u16,
    /// Its link's boot number.
    pub boot: u32,
    /// The last message accepted.
    pub last: FleetMessage,
    /// When (this host's monotonic clock) it was accepted.
    pub t_received_ns: u64,
    /// Its liveliness token is present.
    pub alive: bool,
}

/// The link of one robot.
#[derive(Debug, Clone)]
pub struct LinkCore {
    params: LinkParams,
    frame: SharedFrame,
    boot: u32,
    seq: u32,
    drift: DriftBound,
    estimate: Option<GradientEstimate>,
    t0_ns: Option<u64>,
    frame_valid: bool,
    mode: u8,
    peers: [Option<Peer>; MAX_PEERS],
    counters: LinkCounters,
}

impl LinkCore {
    /// A link that starts with `boot` (drawn at random by the caller, so a restart is told
    /// from loss).
    pub fn new(params: LinkParams, boot: u32) -> Self {
        LinkCore {
            params,
            frame: SharedFrame::new(params.start),
            boot,
            seq: 0,
            drift: DriftBound::new(
                params.start_position_error_m,
                params.start_heading_error_rad,
                params.wheel_radius_error,
            ),
            estimate: None,
            t0_ns: None,
            frame_valid: true,
            mode: 0,
            peers: [None; MAX_PEERS],
            counters: LinkCounters::default(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LinkParams {
        &self.params
    }

    /// Counters so far.
    pub fn counters(&self) -> LinkCounters {
        self.counters
    }

    /// False after the daemon restarted (a new `t0_ns`): its odometry began again wherever
    /// the robot stood, so the measured start no longer places it.
    pub fn frame_valid(&self) -> bool {
        self.frame_valid
    }

    /// The daemon's newest estimate record.
    pub fn on_estimate(&mut self, e: &GradientEstimate) {
        match self.t0_ns {
            Some(t0) if t0 != e.t0_ns => self.frame_valid = false,
            _ => {}
        }
        self.t0_ns = Some(e.t0_ns);
        let axle = self.axle_pose(e);
        if axle.is_finite() {
            self.drift.update(&axle);
        }
        self.estimate = Some(*e);
    }

    /// The daemon's newest estimate record, if any.
    pub fn last_estimate(&self) -> Option<&GradientEstimate> {
        self.estimate.as_ref()
    }

    /// The daemon's mode code (0 before its first record).
    pub fn mode(&self) -> u8 {
        self.mode
    }

    /// The daemon's newest mode record.
    pub fn on_mode(&mut self, m: &ModeState) {
        self.mode = u8::try_from(m.mode).unwrap_or(0);
    }

    /// The axle pose of an estimate's sensor point (the odometry's frame).
    fn axle_pose(&self, e: &GradientEstimate) -> Pose {
        let (s, c) = e.theta_rad.sin_cos();
        Pose::new(e.x_m - self.params.sensor_offset_m * c, e.y_m - self.params.sensor_offset_m * s, e.theta_rad)
    }

    /// How far this robot's shared-frame sensor point may be off now.
    pub fn position_bound_m(&self) -> f64 {
        self.drift.position_m() + self.params.sensor_offset_m * self.drift.heading_rad()
    }

    /// This robot's next fleet message, or `None` while there is nothing fresh to say (no
    /// estimate yet, or the newest is older than `max_age_ns`: the daemon is gone). `now_ns`
    /// is this host's monotonic clock, `unix_minus_mono_ns` its realtime minus monotonic.
    pub fn message(&mut self, now_ns: u64, unix_minus_mono_ns: i64) -> Option<FleetMessage> {
        let e = self.estimate?;
        if now_ns.saturating_sub(e.t_ns) > self.params.max_age_ns {
            return None;
        }
        let t_sample_ns = if e.t_sample_ns == 0 { e.t_ns } else { e.t_sample_ns };
        let t_unix_ns = t_sample_ns.saturating_add_signed(unix_minus_mono_ns);
        let shared = self.frame.to_shared(&Pose::new(e.x_m, e.y_m, e.theta_rad));
        let h = self.params.start.theta_rad;
        let (gx, gy) = rotate(h, e.grad_x, e.grad_y);
        let (pxx, pxy, pyy) = rotate_cov(h, e.p_xx, e.p_xy, e.p_yy);
        let mut bits = 0u8;
        if e.flags.contains(EstimateFlags::SOURCE_FOUND) {
            bits |= flags::SOURCE_FOUND;
        }
        if e.flags.contains(EstimateFlags::STALE_INPUT) {
            bits |= flags::STALE_INPUT;
        }
        let in_range = |v: f64| v.is_finite() && v.abs() <= f64::from(crate::wire::MAX_COORD_M);
        if self.frame_valid && in_range(shared.x_m) && in_range(shared.y_m) {
            bits |= flags::POSITION_VALID;
        }
        let estimate_ok = e.flags.contains(EstimateFlags::VALID)
            && [gx, gy, pxx, pxy, pyy].iter().all(|v| v.is_finite() && v.abs() < f64::from(f32::MAX))
            && pxx >= 0.0
            && pyy >= 0.0
            && pxx * pyy >= pxy * pxy;
        if estimate_ok {
            bits |= flags::ESTIMATE_VALID;
        }
        let pos = |v: f64| if bits & flags::POSITION_VALID != 0 { v as f32 } else { 0.0 };
        let est = |v: f64| if estimate_ok { v as f32 } else { 0.0 };
        let light =
            if e.value_raw.is_finite() && e.value_raw >= 0.0 { e.value_raw.min(f64::from(f32::MAX)) } else { 0.0 };
        let bound = self.position_bound_m();
        self.seq = self.seq.wrapping_add(1).max(1);
        self.counters.sent += 1;
        // `to_shared` wrapped it to (-pi, pi]; the clamp keeps the f32 rounding inside.
        let heading = shared.theta_rad as f32;
        Some(FleetMessage {
            robot_id: self.params.robot_id,
            mode: self.mode,
            flags: bits,
            seq: self.seq,
            boot: self.boot,
            t_unix_ns,
            x_m: pos(shared.x_m),
            y_m: pos(shared.y_m),
            heading_rad: if bits & flags::POSITION_VALID != 0 {
                heading.clamp(-core::f32::consts::PI, core::f32::consts::PI)
            } else {
                0.0
            },
            pos_bound_m: if bound.is_finite() { bound.min(f64::from(f32::MAX)) as f32 } else { f32::MAX },
            light: light as f32,
            grad_x: est(gx),
            grad_y: est(gy),
            p_xx: est(pxx),
            p_xy: est(pxy),
            p_yy: est(pyy),
        })
    }

    /// A message received on the key of robot `key_id`: checked (the wire rules, the key's
    /// id, not this robot's own, fresh by `max_age_ns` both ways, newer than the last of the
    /// same boot), tracked, and mapped into this robot's controller frame.
    pub fn receive(
        &mut self,
        key_id: u16,
        bytes: &[u8],
        now_ns: u64,
        unix_minus_mono_ns: i64,
    ) -> Result<FleetPeer, Rejection> {
        let result = self.check(key_id, bytes, now_ns, unix_minus_mono_ns);
        self.count(&result);
        result
    }

    /// Counts a message refused before it reached [`Self::receive`] (the transport saw it
    /// was too long, or on a key that names no robot), and gives the rejection back.
    pub fn refuse(&mut self, rejection: Rejection) -> Rejection {
        self.count(&Err(rejection));
        rejection
    }

    fn count(&mut self, result: &Result<FleetPeer, Rejection>) {
        let c = &mut self.counters;
        match result {
            Ok(_) => c.accepted += 1,
            Err(Rejection::Wire(_) | Rejection::IdMismatch { .. } | Rejection::NoRobotKey) => c.invalid += 1,
            Err(Rejection::Own) => c.own += 1,
            Err(Rejection::Stale { .. } | Rejection::Future { .. }) => c.stale += 1,
            Err(Rejection::Old { .. }) => c.old += 1,
            Err(Rejection::Full) => c.full += 1,
            Err(Rejection::FrameLost) => c.unmapped += 1,
        }
    }

    fn check(
        &mut self,
        key_id: u16,
        bytes: &[u8],
        now_ns: u64,
        unix_minus_mono_ns: i64,
    ) -> Result<FleetPeer, Rejection> {
        let m = FleetMessage::decode(bytes)?;
        if m.robot_id != key_id {
            return Err(Rejection::IdMismatch { key: key_id, message: m.robot_id });
        }
        if m.robot_id == self.params.robot_id {
            return Err(Rejection::Own);
        }
        let now_unix_ns = now_ns.saturating_add_signed(unix_minus_mono_ns);
        let max_age = self.params.max_age_ns;
        let age_ns = now_unix_ns.saturating_sub(m.t_unix_ns);
        if age_ns > max_age {
            return Err(Rejection::Stale { robot: m.robot_id, age_ms: age_ns / 1_000_000 });
        }
        let ahead_ns = m.t_unix_ns.saturating_sub(now_unix_ns);
        if ahead_ns > max_age {
            return Err(Rejection::Future { robot: m.robot_id, ahead_ms: ahead_ns / 1_000_000 });
        }
        self.track(&m, now_ns)?;
        if !self.frame_valid {
            return Err(Rejection::FrameLost);
        }
        Ok(self.map(&m, now_ns, age_ns, unix_minus_mono_ns))
    }

    /// Records `m` in the table: a new boot restarts the sequence, otherwise it must be newer.
    fn track(&mut self, m: &FleetMessage, now_ns: u64) -> Result<(), Rejection> {
        self.forget(now_ns);
        let slot = match self.peers.iter().position(|p| p.is_some_and(|p| p.id == m.robot_id)) {
            Some(i) => i,
            None => self.peers.iter().position(Option::is_none).ok_or(Rejection::Full)?,
        };
        if let Some(p) = &self.peers[slot] {
            if p.boot == m.boot && m.seq <= p.last.seq {
                return Err(Rejection::Old { robot: m.robot_id, seq: m.seq, last: p.last.seq });
            }
            if p.boot != m.boot {
                self.counters.peer_restarts += 1;
            }
        }
        let alive = self.peers[slot].is_none_or(|p| p.alive);
        self.peers[slot] = Some(Peer { id: m.robot_id, boot: m.boot, last: *m, t_received_ns: now_ns, alive });
        Ok(())
    }

    /// Drops peers silent for longer than `forget_after_ns`.
    pub fn forget(&mut self, now_ns: u64) {
        let limit = self.params.forget_after_ns;
        for p in &mut self.peers {
            if p.is_some_and(|q| now_ns.saturating_sub(q.t_received_ns) > limit) {
                *p = None;
            }
        }
    }

    /// A liveliness change: `alive` false when robot `id`'s token went (its link stopped or
    /// the network between them did).
    pub fn on_alive(&mut self, id: u16, alive: bool) {
        if let Some(p) = self.peers.iter_mut().flatten().find(|p| p.id == id) {
            p.alive = alive;
        }
    }

    /// The peers in the table.
    pub fn peers(&self) -> impl Iterator<Item = &Peer> {
        self.peers.iter().flatten()
    }

    /// A peer's message in this robot's controller frame.
    fn map(&self, m: &FleetMessage, now_ns: u64, age_ns: u64, unix_minus_mono_ns: i64) -> FleetPeer {
        let shared = Pose::new(f64::from(m.x_m), f64::from(m.y_m), f64::from(m.heading_rad));
        let odom = self.frame.to_odom(&shared);
        let h = self.params.start.theta_rad;
        let (gx, gy) = rotate(-h, f64::from(m.grad_x), f64::from(m.grad_y));
        let (pxx, pxy, pyy) = rotate_cov(-h, f64::from(m.p_xx), f64::from(m.p_xy), f64::from(m.p_yy));
        let mut flags = PeerFlags::NONE;
        for (bit, flag) in [
            (flags::SOURCE_FOUND, PeerFlags::SOURCE_FOUND),
            (flags::STALE_INPUT, PeerFlags::STALE_INPUT),
            (flags::POSITION_VALID, PeerFlags::POSITION_VALID),
            (flags::ESTIMATE_VALID, PeerFlags::ESTIMATE_VALID),
        ] {
            if m.has(bit) {
                flags.insert(flag);
            }
        }
        let t_sample_ns = m.t_unix_ns.saturating_add_signed(unix_minus_mono_ns.saturating_neg());
        FleetPeer {
            t_ns: now_ns,
            t_sample_ns,
            age_ns,
            robot_id: u32::from(m.robot_id),
            mode: u32::from(m.mode),
            flags,
            peer_seq: m.seq,
            x_m: odom.x_m,
            y_m: odom.y_m,
            heading_rad: odom.theta_rad,
            pos_bound_m: f64::from(m.pos_bound_m) + self.position_bound_m(),
            light: f64::from(m.light),
            grad_x: gx,
            grad_y: gy,
            p_xx: pxx,
            p_xy: pxy,
            p_yy: pyy,
            ..FleetPeer::zeroed()
        }
    }
}

/// `(x, y)` turned by `a`.
fn rotate(a: f64, x: f64, y: f64) -> (f64, f64) {
    let (s, c) = a.sin_cos();
    (c * x - s * y, s * x + c * y)
}

/// `R P R^T` for the rotation by `a`, as (xx, xy, yy).
fn rotate_cov(a: f64, xx: f64, xy: f64, yy: f64) -> (f64, f64, f64) {
    let (s, c) = a.sin_cos();
    (
        c * c * xx - 2.0 * s * c * xy + s * s * yy,
        s * c * (xx - yy) + (c * c - s * s) * xy,
        s * s * xx + 2.0 * s * c * xy + c * c * yy,
    )
}
