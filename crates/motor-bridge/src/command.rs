//! What the wheels get this cycle: the newest command if it is fresh and sane, clamped to
//! the limits, otherwise zero. Pure (time is passed in), so every rule has a unit test.
//!
//! The command carries the daemon's motion twice, as a twist and as wheel speeds computed
//! with the daemon's geometry. Each path takes the form its device takes (the OpenCR the
//! twist, the XL430 pair the wheel speeds), so the bridge never converts one into the other
//! with a geometry of its own. The limits are checked on both forms of the chosen one; the
//! form a path does not send is derived with the Burger's geometry (the OpenCR firmware's
//! own), only to check the wheel or body limits.

use lightseek_bus::{CommandFlags, WheelCommand};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits, MotorKind, Twist, WheelSpeeds, twist_to_wheels, wheels_to_twist};

/// A command that is safe to send, as the wheel drives take it.
pub use lightseek_device::Drive;

/// How [`clamp`] changed a command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clamped {
    /// Zero instead: a value was not finite (or overflowed on the way).
    pub rejected: bool,
    /// The factor the motion was scaled by to fit the limits (1 = within them).
    pub scale: f64,
}

/// Why the wheels are commanded to zero by the watchdog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StaleReason {
    /// No command received yet.
    NeverReceived,
    /// The newest command arrived longer ago than the timeout.
    Timeout,
    /// The newest command's own `t_ns` is older than the timeout (a stuck or replayed publisher).
    OldTimestamp,
    /// The command publisher left or died.
    PublisherGone,
}

impl StaleReason {
    /// For logs.
    pub const fn describe(self) -> &'static str {
        match self {
            Self::NeverReceived => "no command received yet",
            Self::Timeout => "no fresh command within the timeout",
            Self::OldTimestamp => "newest command's timestamp is older than the timeout",
            Self::PublisherGone => "command publisher left",
        }
    }
}

/// The wheel command chosen for one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// Finite and within the limits (zero when stale or refused).
    pub drive: Drive,
    /// `seq` of the command this is derived from; 0 when the watchdog zeroed the wheels.
    pub seq: u64,
    /// `Some` when the watchdog zeroed the wheels.
    pub stale: Option<StaleReason>,
    /// The command had a non-finite value and was replaced by zero.
    pub rejected: bool,
    /// The command asked for more than the limits and was scaled down.
    pub saturated: bool,
    /// This cycle the watchdog went from "fresh" to "zeroed" (log and count once).
    pub became_stale: bool,
    /// This cycle a fresh command follows a zeroed period.
    pub became_fresh: bool,
    /// The command has not been decided on before (a new `seq`).
    pub is_new: bool,
}

/// Holds the newest command and decides, every cycle, whether it still counts.
#[derive(Debug, Clone)]
pub struct CommandWatchdog {
    timeout_ns: u64,
    kind: MotorKind,
    limits: DriveLimits,
    newest: Option<Received>,
    stale: bool,
    gone: bool,
    last_seq_decided: u64,
}

#[derive(Debug, Clone, Copy)]
struct Received {
    command: WheelCommand,
    at_ns: u64,
}

impl CommandWatchdog {
    /// Starts zeroed ("never received"), which is not counted as a transition; `kind` is the
    /// path whose form of the command counts.
    pub fn new(timeout_ns: u64, kind: MotorKind, limits: DriveLimits) -> Self {
        Self { timeout_ns, kind, limits, newest: None, stale: true, gone: false, last_seq_decided: 0 }
    }

    /// The publisher left: the held command is dropped at once rather than at the timeout.
    pub fn publisher_gone(&mut self) {
        self.newest = None;
        self.gone = true;
    }

    /// True after [`Self::publisher_gone`] until the next command.
    pub fn is_gone(&self) -> bool {
        self.gone
    }

    /// Records a command received at `now_ns`; true unless it is the command already held
    /// (same `seq`), i.e. true when there is something new to write.
    pub fn receive(&mut self, command: WheelCommand, now_ns: u64) -> bool {
        let new = self.newest.is_none_or(|r| r.command.seq != command.seq);
        self.newest = Some(Received { command, at_ns: now_ns });
        self.gone = false;
        new
    }

    /// The command for the cycle at `now_ns`.
    pub fn decide(&mut self, now_ns: u64) -> Decision {
        let stale_reason = match self.newest {
            None if self.gone => Some(StaleReason::PublisherGone),
            None => Some(StaleReason::NeverReceived),
            Some(r) if now_ns.saturating_sub(r.at_ns) > self.timeout_ns => Some(StaleReason::Timeout),
            Some(r) if r.command.t_ns != 0 && now_ns.saturating_sub(r.command.t_ns) > self.timeout_ns => {
                Some(StaleReason::OldTimestamp)
            }
            Some(_) => None,
        };
        let was_stale = self.stale;
        self.stale = stale_reason.is_some();
        let mut decision = Decision {
            drive: Drive::default(),
            seq: 0,
            stale: stale_reason,
            rejected: false,
            saturated: false,
            became_stale: !was_stale && self.stale,
            became_fresh: was_stale && !self.stale,
            is_new: false,
        };
        let Some(received) = self.newest.filter(|_| stale_reason.is_none()) else {
            return decision;
        };
        let command = received.command;
        decision.seq = command.seq;
        decision.is_new = command.seq != self.last_seq_decided;
        self.last_seq_decided = command.seq;
        let (drive, clamped) = clamp(&command, self.kind, &self.limits);
        decision.drive = drive;
        decision.rejected = clamped.rejected;
        decision.saturated = clamped.scale < 1.0 && !clamped.rejected;
        decision
    }
}

/// The safe version of one command for the `kind` path: a deliberate stop (`STOPPED`,
/// `STALE_INPUT`) is zero; a command with any non-finite speed is zero and rejected;
/// anything else is the path's form of the command (OpenCR: the twist, XL430: the wheel
/// speeds), scaled down (direction kept) so that neither form exceeds a limit.
pub fn clamp(command: &WheelCommand, kind: MotorKind, limits: &DriveLimits) -> (Drive, Clamped) {
    const REJECTED: Clamped = Clamped { rejected: true, scale: 0.0 };
    if command.flags.intersects(CommandFlags::STOPPED | CommandFlags::STALE_INPUT) {
        return (Drive::default(), Clamped { rejected: false, scale: 1.0 });
    }
    let speeds = [command.linear_mps, command.angular_radps, command.left_radps, command.right_radps];
    if !speeds.iter().all(|v| v.is_finite()) {
        return (Drive::default(), REJECTED);
    }
    // The Burger's geometry, only for the form this path does not send (see the module doc).
    let burger = DiffDriveGeometry::TB3_BURGER;
    let demand = match kind {
        MotorKind::Opencr => {
            let twist = Twist { linear_mps: command.linear_mps, angular_radps: command.angular_radps };
            Drive { twist, wheels: twist_to_wheels(twist, &burger) }
        }
        MotorKind::Xl430 => {
            let wheels = WheelSpeeds { left_radps: command.left_radps, right_radps: command.right_radps };
            Drive { twist: wheels_to_twist(wheels, &burger), wheels }
        }
    };
    let ratio = [
        demand.twist.linear_mps.abs() / limits.max_linear_mps,
        demand.twist.angular_radps.abs() / limits.max_angular_radps,
        demand.wheels.left_radps.abs() / limits.max_wheel_radps,
        demand.wheels.right_radps.abs() / limits.max_wheel_radps,
    ]
    .into_iter()
    .fold(0.0_f64, f64::max);
    // Finite inputs can still overflow on the way (1e308 rad/s): refuse rather than guess.
    if !ratio.is_finite() {
        return (Drive::default(), REJECTED);
    }
    let scale = if ratio > 1.0 { 1.0 / ratio } else { 1.0 };
    let drive = Drive {
        twist: Twist { linear_mps: demand.twist.linear_mps * scale, angular_radps: demand.twist.angular_radps * scale },
        wheels: WheelSpeeds {
            left_radps: demand.wheels.left_radps * scale,
            right_radps: demand.wheels.right_radps * scale,
        },
    };
    (drive, Clamped { rejected: false, scale })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;
    const L: DriveLimits = DriveLimits::TB3_BURGER;
    const XL430: MotorKind = MotorKind::Xl430;
    const OPENCR: MotorKind = MotorKind::Opencr;

    /// A command as the daemon sends it: the wheel speeds and the same motion as a twist.
    fn cmd(seq: u64, t_ns: u64, left: f64, right: f64) -> WheelCommand {
        let wheels = WheelSpeeds { left_radps: left, right_radps: right };
        let twist = wheels_to_twist(wheels, &DiffDriveGeometry::TB3_BURGER);
        WheelCommand {
            seq,
            t_ns,
            left_radps: left,
            right_radps: right,
            linear_mps: twist.linear_mps,
            angular_radps: twist.angular_radps,
            ..WheelCommand::zeroed()
        }
    }

    fn within_limits(d: &Drive) -> bool {
        let eps = 1e-9;
        d.twist.linear_mps.abs() <= L.max_linear_mps + eps
            && d.twist.angular_radps.abs() <= L.max_angular_radps + eps
            && d.wheels.left_radps.abs() <= L.max_wheel_radps + eps
            && d.wheels.right_radps.abs() <= L.max_wheel_radps + eps
    }

    #[test]
    fn a_fresh_command_in_range_passes_unchanged() {
        for kind in MotorKind::ALL {
            let mut w = CommandWatchdog::new(200 * MS, kind, L);
            w.receive(cmd(7, 1000 * MS, 2.0, 3.0), 1001 * MS);
            let d = w.decide(1010 * MS);
            assert_eq!(d.stale, None);
            assert_eq!(d.seq, 7);
            assert!(d.became_fresh && d.is_new && !d.rejected && !d.saturated);
            assert!((d.drive.wheels.left_radps - 2.0).abs() < 1e-12, "{kind}");
            assert!((d.drive.wheels.right_radps - 3.0).abs() < 1e-12, "{kind}");
            // v = r (wl + wr) / 2, w = r (wr - wl) / L
            assert!((d.drive.twist.linear_mps - 0.033 * 2.5).abs() < 1e-12, "{kind}");
            assert!((d.drive.twist.angular_radps - 0.033 * 1.0 / 0.160).abs() < 1e-12, "{kind}");
            // Same command next cycle: not new any more.
            assert!(!w.decide(1030 * MS).is_new);
        }
    }

    #[test]
    fn each_path_takes_its_own_form_of_the_command() {
        // A daemon with another geometry: its twist and wheel speeds disagree under the
        // Burger's. The OpenCR gets the daemon's twist, the XL430 pair its wheel speeds.
        let mut c = cmd(1, 0, 2.0, 2.0);
        c.linear_mps = 0.05;
        c.angular_radps = 0.5;
        let (d, clamped) = clamp(&c, OPENCR, &L);
        assert_eq!(d.twist, Twist { linear_mps: 0.05, angular_radps: 0.5 });
        assert_eq!(clamped, Clamped { rejected: false, scale: 1.0 });
        let (d, _) = clamp(&c, XL430, &L);
        assert_eq!(d.wheels, WheelSpeeds { left_radps: 2.0, right_radps: 2.0 });
        // A publisher that fills only the twist moves the OpenCR and leaves the XL430 still.
        let twist_only = WheelCommand { linear_mps: 0.1, ..WheelCommand::zeroed() };
        assert_eq!(clamp(&twist_only, OPENCR, &L).0.twist.linear_mps, 0.1);
        assert_eq!(clamp(&twist_only, XL430, &L).0, Drive::default());
    }

    #[test]
    fn the_watchdog_zeroes_after_the_timeout_once() {
        let mut w = CommandWatchdog::new(200 * MS, XL430, L);
        let d = w.decide(0);
        assert_eq!(d.stale, Some(StaleReason::NeverReceived));
        assert!(!d.became_stale, "starting zeroed is not a transition");
        w.receive(cmd(1, 10 * MS, 3.0, 3.0), 10 * MS);
        assert_eq!(w.decide(210 * MS).stale, None, "exactly at the timeout still counts");
        let d = w.decide(211 * MS);
        assert_eq!(d.stale, Some(StaleReason::Timeout));
        assert_eq!((d.seq, d.drive.wheels), (0, WheelSpeeds::default()));
        assert!(d.became_stale);
        assert!(!w.decide(231 * MS).became_stale, "counted once");
        w.receive(cmd(2, 240 * MS, 1.0, 1.0), 240 * MS);
        let d = w.decide(250 * MS);
        assert!(d.became_fresh && d.stale.is_none() && d.seq == 2);
    }

    #[test]
    fn an_old_timestamp_is_stale_even_if_just_received() {
        let mut w = CommandWatchdog::new(200 * MS, OPENCR, L);
        w.receive(cmd(3, 100 * MS, 1.0, 1.0), 400 * MS);
        assert_eq!(w.decide(401 * MS).stale, Some(StaleReason::OldTimestamp));
        // t_ns 0 means "no timestamp": only the arrival time counts.
        w.receive(cmd(4, 0, 1.0, 1.0), 500 * MS);
        assert_eq!(w.decide(501 * MS).stale, None);
    }

    #[test]
    fn publisher_gone_zeroes_at_once() {
        let mut w = CommandWatchdog::new(200 * MS, XL430, L);
        w.receive(cmd(1, 10 * MS, 3.0, 3.0), 10 * MS);
        assert!(w.decide(20 * MS).stale.is_none());
        w.publisher_gone();
        let d = w.decide(30 * MS);
        assert_eq!(d.stale, Some(StaleReason::PublisherGone));
        assert!(d.became_stale);
    }

    #[test]
    fn stop_flags_give_zero_but_are_not_watchdog_zeroings() {
        let mut w = CommandWatchdog::new(200 * MS, OPENCR, L);
        for flags in [CommandFlags::STOPPED, CommandFlags::STALE_INPUT] {
            let mut c = cmd(5, 10 * MS, 4.0, -4.0);
            c.flags = flags;
            w.receive(c, 10 * MS);
            let d = w.decide(20 * MS);
            assert_eq!(d.stale, None);
            assert_eq!(d.seq, 5);
            assert_eq!(d.drive, Drive::default());
            assert!(!d.rejected);
        }
    }

    #[test]
    fn non_finite_commands_are_rejected_as_zero() {
        for kind in MotorKind::ALL {
            for (l, r) in [(f64::NAN, 1.0), (1.0, f64::INFINITY), (f64::NEG_INFINITY, f64::NAN), (f64::MAX, f64::MAX)] {
                let (d, clamped) = clamp(&cmd(1, 0, l, r), kind, &L);
                assert!(clamped.rejected, "{kind} ({l}, {r})");
                assert_eq!(d, Drive::default());
            }
            // A non-finite twist is as bad as a non-finite wheel speed, whichever form is sent.
            let c =
                WheelCommand { angular_radps: f64::NAN, left_radps: 1.0, right_radps: 1.0, ..WheelCommand::zeroed() };
            assert!(clamp(&c, kind, &L).1.rejected, "{kind}");
        }
    }

    #[test]
    fn huge_commands_are_scaled_down_keeping_direction() {
        let cases = [(100.0, 100.0), (-50.0, -50.0), (-30.0, 30.0), (1e6, 2e6), (7.0, 6.0), (1e300, -1e300)];
        for kind in MotorKind::ALL {
            for (l, r) in cases {
                let (d, clamped) = clamp(&cmd(1, 0, l, r), kind, &L);
                assert!(!clamped.rejected, "{kind} ({l}, {r})");
                assert!(within_limits(&d), "{kind} ({l}, {r}) -> {d:?}");
                assert!(clamped.scale < 1.0);
                // Direction kept: the ratio of the wheel speeds is unchanged.
                let demand = (l.atan2(r) * 1e9).round();
                let got = (d.wheels.left_radps.atan2(d.wheels.right_radps) * 1e9).round();
                assert_eq!(demand, got, "{kind} ({l}, {r}) -> {d:?}");
            }
        }
        // Straight ahead at 100 rad/s: 0.22 m/s would be 6.667 rad/s per wheel, above the
        // wheel limit (265 x 0.229 rpm = 6.35492 rad/s), so the wheel limit binds.
        let (d, _) = clamp(&cmd(1, 0, 100.0, 100.0), XL430, &L);
        assert!((d.wheels.left_radps - L.max_wheel_radps).abs() < 1e-9, "{d:?}");
        assert!((L.max_wheel_radps - 6.35492).abs() < 1e-5);
        let mut w = CommandWatchdog::new(200 * MS, XL430, L);
        w.receive(cmd(9, 0, 100.0, 100.0), 0);
        assert!(w.decide(0).saturated);
    }
}
