//! The `/cmd_vel` gate: what a network message must pass before it becomes a manual command
//! on the bus. Anyone on the DDS domain can publish `/cmd_vel`, so the gate refuses what no
//! teleop sends (non-finite numbers; a `TwistStamped` stamped longer than the deadman ago or
//! too far ahead of the bridge's clock: a replay, or a queue drained after a stall; a second
//! publisher while the first is active; more messages than a teleop sends, the flood) and
//! scales down what a teleop may overshoot (both axes by one factor, so that each is within
//! its drive limit and the wheels within theirs: the ratio v/w, the turn radius, is kept).
//! The daemon applies its own limits and deadman again: the gate is the first check, not the
//! only one. Every refusal and clamp is counted for the process's health.

use lightseek_bus::payload::MANUAL_DEADMAN_NS;
use lightseek_tb3::{DiffDriveGeometry, DriveLimits, Twist, twist_to_wheels};

use crate::msg::builtin::Time;
use crate::stamp::ClockOffset;

/// A message's sender: the DDS writer's GUID (16 bytes).
pub type PublisherId = [u8; 16];

/// A stamped message older than this on the bridge's ROS clock is refused: the daemon's
/// deadman (0.5 s), the longest a command may hold.
pub const STAMP_MAX_AGE_NS: i64 = MANUAL_DEADMAN_NS as i64;
/// A stamped message more than this ahead of the bridge's ROS clock is refused (0.5 s): a
/// sender's clock that far off is not synchronised, and a stamp from the future would not
/// age out as a replay.
pub const STAMP_MAX_LEAD_NS: i64 = 500_000_000;

/// One `/cmd_vel` message, as the gate judges it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmdVelMsg {
    /// Its sender.
    pub from: PublisherId,
    /// The header's stamp (ROS time) of a `TwistStamped`; `None` for a `Twist`. A zero
    /// stamp (a sender that does not fill it) counts as none.
    pub stamp: Option<Time>,
    /// `linear.x`, m/s.
    pub linear_x: f64,
    /// `angular.z`, rad/s.
    pub angular_z: f64,
    /// `linear.y`, `linear.z`, `angular.x`, `angular.y`: a TB3 ignores them (checked for
    /// finiteness only).
    pub others: [f64; 4],
}

impl CmdVelMsg {
    /// A `Twist` (no stamp).
    pub fn plain(from: PublisherId, linear_x: f64, angular_z: f64, others: [f64; 4]) -> CmdVelMsg {
        CmdVelMsg { from, stamp: None, linear_x, angular_z, others }
    }
}

/// Why a message was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// A used field (`linear.x`, `angular.z`) or an ignored one is NaN or infinite.
    NonFinite,
    /// Another publisher holds `/cmd_vel`: it sent within `owner_hold_ns`.
    SecondPublisher,
    /// More than the rate allows (token bucket of `burst` at `max_rate_hz`).
    Flood,
    /// A `TwistStamped` stamped more than [`STAMP_MAX_AGE_NS`] before the bridge's ROS now.
    OldStamp,
    /// A `TwistStamped` stamped more than [`STAMP_MAX_LEAD_NS`] after the bridge's ROS now.
    FutureStamp,
}

/// What the gate made of one message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Forward this twist; `clamped` when it was cut to the limits.
    Accept {
        /// The twist to command.
        twist: Twist,
        /// Some axis was over its limit.
        clamped: bool,
        /// The manual command's stamp (monotonic), which the daemon's deadman counts from:
        /// the receipt for a `Twist` (or a zero stamp), the message's own stamp on the
        /// monotonic clock for a `TwistStamped`, never later than the receipt.
        t_ns: u64,
    },
    /// Dropped, with the reason.
    Refuse(Refusal),
}

/// The gate's counters since start (the process's health).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GateCounters {
    /// Accepted, clamped or not.
    pub accepted: u64,
    /// Accepted but clamped.
    pub clamped: u64,
    /// Refused: non-finite.
    pub non_finite: u64,
    /// Refused: a second publisher.
    pub second_publisher: u64,
    /// Refused: flood.
    pub flood: u64,
    /// Refused: stamped longer than the deadman ago.
    pub old_stamp: u64,
    /// Refused: stamped too far ahead.
    pub future_stamp: u64,
}

impl GateCounters {
    /// Every refusal.
    pub fn refused(&self) -> u64 {
        self.non_finite + self.second_publisher + self.flood + self.old_stamp + self.future_stamp
    }
}

/// The gate's rules (from `[cmd_vel]`, validated by the config).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateRules {
    /// Limits each axis and the wheels are clamped to (within the robot's).
    pub limits: DriveLimits,
    /// The drive, for the wheel limit.
    pub geometry: DiffDriveGeometry,
    /// Sustained message rate allowed.
    pub max_rate_hz: f64,
    /// Messages allowed at once above the rate.
    pub burst: u32,
    /// A publisher keeps `/cmd_vel` while it sent within this; another is refused meanwhile.
    pub owner_hold_ns: u64,
}

/// The gate's state.
#[derive(Debug, Clone)]
pub struct CmdVelGate {
    rules: GateRules,
    tokens: f64,
    refill_t_ns: Option<u64>,
    owner: Option<(PublisherId, u64)>,
    counters: GateCounters,
}

impl CmdVelGate {
    /// A gate with a full bucket and no owner.
    pub fn new(rules: GateRules) -> CmdVelGate {
        CmdVelGate {
            rules,
            tokens: f64::from(rules.burst),
            refill_t_ns: None,
            owner: None,
            counters: GateCounters::default(),
        }
    }

    /// The counters.
    pub fn counters(&self) -> GateCounters {
        self.counters
    }

    /// The publisher holding `/cmd_vel` at `now_ns`, if any.
    pub fn owner(&self, now_ns: u64) -> Option<PublisherId> {
        self.owner.filter(|(_, t)| now_ns.saturating_sub(*t) < self.rules.owner_hold_ns).map(|(id, _)| id)
    }

    /// Judges one message received at monotonic `now_ns`; `clock` is the bridge's
    /// monotonic-to-ROS offset (the one its own stamps use), against which a stamp is judged.
    pub fn offer(&mut self, now_ns: u64, clock: ClockOffset, msg: &CmdVelMsg) -> Verdict {
        let CmdVelMsg { from, stamp, linear_x, angular_z, others } = *msg;
        if !(linear_x.is_finite() && angular_z.is_finite() && others.iter().all(|v| v.is_finite())) {
            self.counters.non_finite += 1;
            return Verdict::Refuse(Refusal::NonFinite);
        }
        let t_ns = match stamp.filter(|t| *t != Time::default()) {
            None => now_ns,
            Some(t) => {
                // How far the stamp is ahead of the bridge's ROS now (negative: its age).
                let ahead_ns = t.unix_ns().saturating_sub(clock.stamp(now_ns).unix_ns());
                if ahead_ns < -STAMP_MAX_AGE_NS {
                    self.counters.old_stamp += 1;
                    return Verdict::Refuse(Refusal::OldStamp);
                }
                if ahead_ns > STAMP_MAX_LEAD_NS {
                    self.counters.future_stamp += 1;
                    return Verdict::Refuse(Refusal::FutureStamp);
                }
                // An old stamp holds for what is left of its deadman; one ahead (a clock a
                // little off) no longer than one stamped at receipt.
                now_ns.saturating_add_signed(ahead_ns.min(0))
            }
        };
        if let Some(owner) = self.owner(now_ns)
            && owner != from
        {
            self.counters.second_publisher += 1;
            return Verdict::Refuse(Refusal::SecondPublisher);
        }
        self.refill(now_ns);
        if self.tokens < 1.0 {
            self.counters.flood += 1;
            return Verdict::Refuse(Refusal::Flood);
        }
        self.tokens -= 1.0;
        self.owner = Some((from, now_ns));
        let (twist, clamped) = self.clamp(linear_x, angular_z);
        self.counters.accepted += 1;
        if clamped {
            self.counters.clamped += 1;
        }
        Verdict::Accept { twist, clamped, t_ns }
    }

    fn refill(&mut self, now_ns: u64) {
        if let Some(t0) = self.refill_t_ns {
            let dt_s = now_ns.saturating_sub(t0) as f64 * 1e-9;
            self.tokens = (self.tokens + dt_s * self.rules.max_rate_hz).min(f64::from(self.rules.burst));
        }
        self.refill_t_ns = Some(now_ns);
    }

    /// Scales (v, w) by one factor, never up: the axis furthest over its limit lands on it,
    /// then both again if the wheels are over theirs. Clamping each axis on its own would
    /// change the curvature (1.0 m/s at 0.5 rad/s, a 2 m radius, would become 0.22 m/s at
    /// 0.5 rad/s, 0.44 m).
    fn clamp(&self, linear_x: f64, angular_z: f64) -> (Twist, bool) {
        let l = &self.rules.limits;
        let over = (linear_x.abs() / l.max_linear_mps).max(angular_z.abs() / l.max_angular_radps);
        let (v, w) = if over > 1.0 { (linear_x / over, angular_z / over) } else { (linear_x, angular_z) };
        let mut clamped = over > 1.0;
        let wheels = twist_to_wheels(Twist { linear_mps: v, angular_radps: w }, &self.rules.geometry);
        let peak = wheels.left_radps.abs().max(wheels.right_radps.abs());
        let scale = if peak > l.max_wheel_radps { l.max_wheel_radps / peak } else { 1.0 };
        clamped |= scale < 1.0;
        (Twist { linear_mps: v * scale, angular_radps: w * scale }, clamped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: PublisherId = [1; 16];
    const B: PublisherId = [2; 16];
    const MS: u64 = 1_000_000;

    /// Monotonic 0 is ROS time 1_766_563_200 s (2025-12-24).
    const CLOCK: ClockOffset = ClockOffset { realtime_minus_monotonic_ns: 1_766_563_200_000_000_000 };

    /// A plain `Twist`.
    fn offer(g: &mut CmdVelGate, now_ns: u64, from: PublisherId, v: f64, w: f64, others: [f64; 4]) -> Verdict {
        g.offer(now_ns, CLOCK, &CmdVelMsg::plain(from, v, w, others))
    }

    fn gate() -> CmdVelGate {
        CmdVelGate::new(GateRules {
            limits: DriveLimits::TB3_BURGER,
            geometry: DiffDriveGeometry::TB3_BURGER,
            max_rate_hz: 50.0,
            burst: 5,
            owner_hold_ns: 500 * MS,
        })
    }

    #[test]
    fn in_limits_passes_unchanged() {
        let mut g = gate();
        let v = offer(&mut g, 0, A, 0.1, -0.5, [0.0; 4]);
        assert_eq!(
            v,
            Verdict::Accept { twist: Twist { linear_mps: 0.1, angular_radps: -0.5 }, clamped: false, t_ns: 0 }
        );
        assert_eq!(g.counters().accepted, 1);
    }

    #[test]
    fn non_finite_is_refused_anywhere() {
        let mut g = gate();
        assert_eq!(offer(&mut g, 0, A, f64::NAN, 0.0, [0.0; 4]), Verdict::Refuse(Refusal::NonFinite));
        assert_eq!(offer(&mut g, 0, A, 0.0, f64::INFINITY, [0.0; 4]), Verdict::Refuse(Refusal::NonFinite));
        assert_eq!(offer(&mut g, 0, A, 0.0, 0.0, [0.0, f64::NAN, 0.0, 0.0]), Verdict::Refuse(Refusal::NonFinite));
        assert_eq!(g.counters().non_finite, 3);
        // A refused message takes no ownership.
        assert_eq!(g.owner(0), None);
    }

    #[test]
    fn out_of_range_is_scaled_to_the_axis_limits_then_to_the_wheels() {
        let mut g = gate();
        // 5 m/s forward: 0.22 m/s, then the wheels' 6.355 rad/s x 0.033 m = 0.2097 m/s.
        match offer(&mut g, 0, A, 5.0, 0.0, [0.0; 4]) {
            Verdict::Accept { twist, clamped, .. } => {
                assert!(clamped);
                let wheel_mps = DriveLimits::TB3_BURGER.max_wheel_radps * 0.033;
                assert!((twist.linear_mps - wheel_mps).abs() < 1e-12 && (0.2097..0.2098).contains(&wheel_mps));
                assert_eq!(twist.angular_radps, 0.0);
            }
            v => panic!("{v:?}"),
        }
        // 0.22 m/s and 2.84 rad/s together: wheels at (0.22 + 0.2272) / 0.033 = 13.55 rad/s,
        // over 6.36: both scaled by the same factor.
        match offer(&mut g, MS * 100, A, 0.22, 2.84, [0.0; 4]) {
            Verdict::Accept { twist, clamped, .. } => {
                assert!(clamped);
                let wheels = twist_to_wheels(twist, &DiffDriveGeometry::TB3_BURGER);
                let max = DriveLimits::TB3_BURGER.max_wheel_radps;
                assert!((wheels.right_radps - max).abs() < 1e-9, "{wheels:?}");
                assert!((twist.angular_radps / twist.linear_mps - 2.84 / 0.22).abs() < 1e-9);
            }
            v => panic!("{v:?}"),
        }
        assert_eq!(g.counters().clamped, 2);
    }

    #[test]
    fn clamping_keeps_the_turn_radius() {
        let mut g = gate();
        // 1.0 m/s at 0.5 rad/s: a 2 m radius. Per-axis clamping gave 0.22 m/s at 0.5 rad/s,
        // a 0.44 m radius. Now: linear is 4.545x over, angular 0.176x, so both / 4.545:
        // 0.22 m/s at 0.11 rad/s; wheels (0.22 +- 0.11 x 0.08) / 0.033 = 6.933 rad/s, over
        // 6.355: both x 0.9166 -> 0.2017 m/s at 0.1008 rad/s, still 2 m.
        match offer(&mut g, 0, A, 1.0, 0.5, [0.0; 4]) {
            Verdict::Accept { twist, clamped, .. } => {
                assert!(clamped);
                let radius_m = twist.linear_mps / twist.angular_radps;
                assert!((radius_m - 2.0).abs() < 1e-12, "{twist:?}: radius {radius_m}");
                assert!((twist.linear_mps - 0.2017).abs() < 1e-4, "{twist:?}");
                assert!((twist.angular_radps - 0.1008).abs() < 1e-4, "{twist:?}");
                let wheels = twist_to_wheels(twist, &DiffDriveGeometry::TB3_BURGER);
                assert!((wheels.right_radps - DriveLimits::TB3_BURGER.max_wheel_radps).abs() < 1e-9, "{wheels:?}");
            }
            v => panic!("{v:?}"),
        }
        // Angular the one over: -0.1 m/s at 5.68 rad/s (2x the 2.84): -0.05 m/s at 2.84 rad/s
        // before the wheels; the sign of each axis is kept.
        match offer(&mut g, 100 * MS, A, -0.1, 5.68, [0.0; 4]) {
            Verdict::Accept { twist, clamped, .. } => {
                assert!(clamped);
                assert!(twist.linear_mps < 0.0 && twist.angular_radps > 0.0);
                assert!((twist.linear_mps / twist.angular_radps - (-0.1 / 5.68)).abs() < 1e-12, "{twist:?}");
                assert!(twist.angular_radps <= 2.84);
            }
            v => panic!("{v:?}"),
        }
    }

    #[test]
    fn a_second_publisher_waits_for_the_first_to_fall_silent() {
        let mut g = gate();
        assert!(matches!(offer(&mut g, 0, A, 0.1, 0.0, [0.0; 4]), Verdict::Accept { .. }));
        assert_eq!(offer(&mut g, 100 * MS, B, -0.1, 0.0, [0.0; 4]), Verdict::Refuse(Refusal::SecondPublisher));
        assert!(matches!(offer(&mut g, 200 * MS, A, 0.1, 0.0, [0.0; 4]), Verdict::Accept { .. }));
        // A silent for 500 ms: B takes over.
        assert!(matches!(offer(&mut g, 700 * MS, B, -0.1, 0.0, [0.0; 4]), Verdict::Accept { .. }));
        assert_eq!(g.owner(700 * MS), Some(B));
        assert_eq!(g.counters().second_publisher, 1);
    }

    #[test]
    fn a_flood_is_cut_to_the_rate() {
        let mut g = gate();
        // 1000 messages in 1 s (1 kHz) against 50 Hz with a burst of 5.
        let accepted = (0..1000)
            .filter(|i| matches!(offer(&mut g, i * MS, A, 0.1, 0.0, [0.0; 4]), Verdict::Accept { .. }))
            .count();
        // 5 at once plus 50 per second (the last refill lands at 999 ms).
        assert!((54..=55).contains(&accepted), "{accepted}");
        assert_eq!(g.counters().flood, 1000 - accepted as u64);
        // A teleop's 10 Hz passes whole.
        let mut g = gate();
        assert!((0..100).all(|i| matches!(offer(&mut g, i * 100 * MS, A, 0.1, 0.0, [0.0; 4]), Verdict::Accept { .. })));
    }

    /// A `TwistStamped` at 0.1 m/s stamped `stamp_ms` after monotonic 0 on the ROS clock.
    fn stamped(g: &mut CmdVelGate, now_ms: u64, stamp_ms: i64) -> Verdict {
        let stamp = CLOCK.stamp(0).unix_ns() + stamp_ms * MS as i64;
        let msg = CmdVelMsg { stamp: Some(Time::from_unix_ns(stamp)), ..CmdVelMsg::plain(A, 0.1, 0.0, [0.0; 4]) };
        g.offer(now_ms * MS, CLOCK, &msg)
    }

    fn accepted_at(v: Verdict) -> Option<u64> {
        match v {
            Verdict::Accept { t_ns, .. } => Some(t_ns / MS),
            Verdict::Refuse(_) => None,
        }
    }

    #[test]
    fn a_stamp_older_than_the_deadman_or_far_ahead_is_refused() {
        let mut g = gate();
        // Received at 10 s (ROS 1_766_563_210 s). 0.1 s old: accepted, and the daemon's
        // deadman counts from its stamp, 9.9 s (0.4 s of hold left).
        assert_eq!(accepted_at(stamped(&mut g, 10_000, 9_900)), Some(9_900));
        // 0.5 s old: the deadman's edge, still accepted (with no hold left).
        assert_eq!(accepted_at(stamped(&mut g, 10_100, 9_600)), Some(9_600));
        // 0.501 s old, and a replay 10 s old: refused.
        assert_eq!(stamped(&mut g, 10_200, 9_699), Verdict::Refuse(Refusal::OldStamp));
        assert_eq!(stamped(&mut g, 10_300, 300), Verdict::Refuse(Refusal::OldStamp));
        // 0.4 s ahead (a sender's clock off): accepted, held from the receipt, not longer.
        assert_eq!(accepted_at(stamped(&mut g, 10_400, 10_800)), Some(10_400));
        // 0.501 s and 10 s ahead: refused.
        assert_eq!(stamped(&mut g, 10_500, 11_001), Verdict::Refuse(Refusal::FutureStamp));
        assert_eq!(stamped(&mut g, 10_600, 20_600), Verdict::Refuse(Refusal::FutureStamp));
        let c = g.counters();
        assert_eq!((c.accepted, c.old_stamp, c.future_stamp, c.refused()), (3, 2, 2, 4));
        // A zero stamp is a sender that does not fill it: the receipt, as a plain Twist.
        let zero = CmdVelMsg { stamp: Some(Time::default()), ..CmdVelMsg::plain(A, 0.1, 0.0, [0.0; 4]) };
        assert_eq!(accepted_at(g.offer(10_700 * MS, CLOCK, &zero)), Some(10_700));
    }

    #[test]
    fn a_queue_drained_after_a_stall_is_refused_not_driven() {
        let mut g = gate();
        // A teleop at 10 Hz; the bridge stalls for 2 s and then finds its 10 queued
        // messages (stamped 1.1 .. 2.0 s) at 3.0 s: each is 1.0 .. 1.9 s old.
        let drained: Vec<Verdict> = (0..10).map(|k| stamped(&mut g, 3_000, 1_100 + 100 * k)).collect();
        assert!(drained.iter().all(|v| *v == Verdict::Refuse(Refusal::OldStamp)), "{drained:?}");
        assert_eq!(g.counters().old_stamp, 10);
        // Refused ones take neither the ownership nor a token: the next fresh one drives.
        assert_eq!(g.owner(3_000 * MS), None);
        assert_eq!(accepted_at(stamped(&mut g, 3_010, 3_000)), Some(3_000));
        // A plain Twist has no stamp to judge: the same stall drives it (stamped at receipt).
        let mut g = gate();
        let plain =
            (0..10).filter(|_| matches!(offer(&mut g, 3_000 * MS, A, 0.1, 0.0, [0.0; 4]), Verdict::Accept { .. }));
        assert_eq!(plain.count(), 5, "the flood rule's burst only");
    }
}
