//! The daemon's operating modes (docs/operating.md) as a state machine without bus or clock:
//! requests and manual commands in, the mode, the manual path's safe command and the
//! `ModeState` record out. The node ([`crate::DaemonNode`]) feeds it at each tick, before the
//! tick's command is chosen, so a pause zeroes that very tick.
//!
//! Arbitration, in one place: a valid manual command takes over from any mode (a person at a
//! teleop outranks the controller, as with a joystick over autonomy) except right after a
//! pause: a pause latches, and manual commands are refused until the teleop side has been
//! silent for [`MANUAL_DEADMAN_NS`] (or a start or resume); a second sender (by its bus
//! identity, not its self-declared source code) is refused while the first holds manual; the
//! deadman ends manual in paused, never in seeking (a robot does not drive off on its own
//! after a person took it over). Start and resume restart the controller: its estimate
//! belongs to where and when it stopped.

use lightseek_bus::WheelCommand;
use lightseek_bus::payload::{MANUAL_DEADMAN_NS, ManualCommand, ModeRequest};
use lightseek_bus::{CommandFlags, CommandSource, ModeAction, ModeCause, ModeState, OperatingMode, RequestResult};
use lightseek_core::kinematics::saturate;
use lightseek_core::{DiffDriveGeometry, DriveCommand, DriveLimits, Twist};

use crate::config::StartMode;

/// What a request or a manual command asks of the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub enum Effect {
    /// Nothing: the controller carries on (or stays idle).
    None,
    /// Seek from now with a fresh controller (t = 0 now).
    RestartController,
}

/// Who sent a manual command: the bus's identity of its publisher (iceoryx2's
/// `UniquePublisherId`, the harness's publisher number), not the command's self-declared
/// `source` code, so two local tools that both say `cli` are two senders.
pub type SenderId = u128;

/// What became of one manual command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ManualVerdict {
    /// Within the limits: it drives the wheels.
    Accepted,
    /// Outside the limits: scaled down (direction kept) to the largest that fits, and drives.
    Clamped,
    /// A velocity is NaN or infinite: ignored.
    RefusedNonFinite,
    /// Stamped more than the deadman time before it arrived: ignored.
    RefusedStale,
    /// Another sender holds manual: ignored.
    RefusedOtherSource,
    /// A pause latched manual out: refused until the teleop side has been silent for
    /// [`MANUAL_DEADMAN_NS`] (each refused command restarts that wait), or a start or resume.
    RefusedPaused,
    /// The `source` code is none of [`CommandSource`]'s: ignored.
    RefusedUnknownSource,
}

impl ManualVerdict {
    /// True when the command drives the wheels (accepted or clamped).
    pub fn drives(self) -> bool {
        matches!(self, ManualVerdict::Accepted | ManualVerdict::Clamped)
    }
}

/// Manual commands refused since start, by reason (their sum is `ModeState::manual_refused`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ManualRefusals {
    /// A velocity was NaN or infinite.
    pub non_finite: u64,
    /// Stamped too long ago for the hold to reach the next tick.
    pub stale: u64,
    /// From a second sender while another held manual.
    pub other_sender: u64,
    /// After a pause, before the teleop side fell silent.
    pub paused: u64,
    /// An unknown source code.
    pub unknown_source: u64,
}

/// The source holding manual and what it commands.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ManualHold {
    sender: SenderId,
    source: u32,
    /// The wheels get zero from the first tick that would carry the command past this.
    expires_ns: u64,
    drive: DriveCommand,
}

/// The mode, its cause, the manual hold and the counters `ModeState` reports.
#[derive(Debug, Clone)]
pub struct ModeMachine {
    geometry: DiffDriveGeometry,
    limits: DriveLimits,
    period_ns: u64,
    mode: OperatingMode,
    cause: ModeCause,
    t_mode_ns: u64,
    manual: Option<ManualHold>,
    /// After a pause: manual commands are refused before this time (each one refused
    /// pushes it to its arrival plus [`MANUAL_DEADMAN_NS`]); `None` once a start or resume
    /// cleared it.
    pause_latch_until_ns: Option<u64>,
    /// The tick that took the last manual command of a known source (any verdict): the
    /// teleop side's silence counts from it.
    last_manual_ns: Option<u64>,
    refusals: ManualRefusals,
    /// The record without `seq`/`t_ns`: request echo and counters.
    record: ModeState,
    changed: bool,
}

impl ModeMachine {
    /// The machine in `start` at `now_ns`, for a drive with `geometry` and `limits` ticking every
    /// `period_ns` (the deadman zeroes at the last tick before a command's expiry).
    pub fn new(
        start: StartMode,
        geometry: DiffDriveGeometry,
        limits: DriveLimits,
        period_ns: u64,
        now_ns: u64,
    ) -> Self {
        let mode = match start {
            StartMode::Paused => OperatingMode::Paused,
            StartMode::Seeking => OperatingMode::Seeking,
        };
        ModeMachine {
            geometry,
            limits,
            period_ns,
            mode,
            cause: ModeCause::Boot,
            t_mode_ns: now_ns,
            manual: None,
            pause_latch_until_ns: None,
            last_manual_ns: None,
            refusals: ManualRefusals::default(),
            record: ModeState::zeroed(),
            changed: true,
        }
    }

    /// The mode now.
    pub fn mode(&self) -> OperatingMode {
        self.mode
    }

    /// What put the daemon in this mode.
    pub fn cause(&self) -> ModeCause {
        self.cause
    }

    /// True while the controller drives (seeking or found).
    pub fn seeking(&self) -> bool {
        matches!(self.mode, OperatingMode::Seeking | OperatingMode::Found)
    }

    /// Handles one request at `now_ns` (docs/operating.md has the table).
    pub fn request(&mut self, now_ns: u64, req: &ModeRequest) -> Effect {
        let action = ModeAction::from_code(req.action).filter(|_| req.request_id != 0);
        let (result, effect) = match action {
            None => (RequestResult::Refused, Effect::None),
            Some(ModeAction::Start) => {
                self.pause_latch_until_ns = None;
                self.enter(OperatingMode::Seeking, ModeCause::Request, now_ns);
                (RequestResult::Accepted, Effect::RestartController)
            }
            Some(ModeAction::Pause) => {
                // Latched even when already paused: a teleop that keeps publishing must not
                // take the robot back at its next command.
                self.latch_pause();
                if self.mode == OperatingMode::Paused {
                    (RequestResult::Unchanged, Effect::None)
                } else {
                    self.enter(OperatingMode::Paused, ModeCause::Request, now_ns);
                    (RequestResult::Accepted, Effect::None)
                }
            }
            Some(ModeAction::Resume) if self.seeking() => (RequestResult::Unchanged, Effect::None),
            Some(ModeAction::Resume) => {
                self.pause_latch_until_ns = None;
                self.enter(OperatingMode::Seeking, ModeCause::Request, now_ns);
                (RequestResult::Accepted, Effect::RestartController)
            }
        };
        let r = &mut self.record;
        (r.request_id, r.request_action, r.request_source) = (req.request_id, req.action, req.source);
        r.request_result = result.code();
        r.requests += 1;
        self.changed = true;
        effect
    }

    /// Handles one manual command from `sender` that arrived by `now_ns`: refused, or it takes
    /// over (from any mode) and holds until its expiry, [`MANUAL_DEADMAN_NS`] after its stamp
    /// (or its arrival, for a command stamped 0 or in the future).
    pub fn manual(&mut self, now_ns: u64, sender: SenderId, cmd: &ManualCommand) -> ManualVerdict {
        let verdict = self.judge(now_ns, sender, cmd);
        let r = &mut self.refusals;
        match verdict {
            ManualVerdict::Accepted | ManualVerdict::Clamped => self.record.manual_accepted += 1,
            ManualVerdict::RefusedNonFinite => r.non_finite += 1,
            ManualVerdict::RefusedStale => r.stale += 1,
            ManualVerdict::RefusedOtherSource => r.other_sender += 1,
            ManualVerdict::RefusedPaused => r.paused += 1,
            ManualVerdict::RefusedUnknownSource => r.unknown_source += 1,
        }
        if !verdict.drives() {
            self.record.manual_refused += 1;
        }
        if verdict == ManualVerdict::Clamped {
            self.record.manual_clamped += 1;
        }
        verdict
    }

    /// Manual commands refused so far, by reason.
    pub fn refusals(&self) -> ManualRefusals {
        self.refusals
    }

    /// True while a pause keeps manual commands out at `now_ns`.
    pub fn pause_latched(&self, now_ns: u64) -> bool {
        self.pause_latch_until_ns.is_some_and(|until| now_ns < until)
    }

    /// Manual commands are refused until the teleop side has been silent for
    /// [`MANUAL_DEADMAN_NS`]: from the last one taken (none within that time: no latch).
    fn latch_pause(&mut self) {
        if let Some(last_ns) = self.last_manual_ns {
            self.push_latch(last_ns);
        }
    }

    fn push_latch(&mut self, heard_ns: u64) {
        let until = heard_ns.saturating_add(MANUAL_DEADMAN_NS);
        self.pause_latch_until_ns = Some(self.pause_latch_until_ns.map_or(until, |u| u.max(until)));
    }

    fn judge(&mut self, now_ns: u64, sender: SenderId, cmd: &ManualCommand) -> ManualVerdict {
        if CommandSource::from_code(cmd.source).is_none() {
            return ManualVerdict::RefusedUnknownSource;
        }
        self.last_manual_ns = Some(now_ns);
        if !(cmd.linear_mps.is_finite() && cmd.angular_radps.is_finite()) {
            return ManualVerdict::RefusedNonFinite;
        }
        if self.pause_latched(now_ns) {
            // The teleop is still talking: keep it out for another deadman time.
            self.push_latch(now_ns);
            return ManualVerdict::RefusedPaused;
        }
        let stamp_ns = if cmd.t_ns == 0 || cmd.t_ns > now_ns { now_ns } else { cmd.t_ns };
        // Stale by the deadman's own test: a hold that would not reach the next tick.
        if now_ns.saturating_add(self.period_ns) > stamp_ns.saturating_add(MANUAL_DEADMAN_NS) {
            return ManualVerdict::RefusedStale;
        }
        if let Some(hold) = self.manual
            && hold.sender != sender
            && self.mode == OperatingMode::Manual
        {
            return ManualVerdict::RefusedOtherSource;
        }
        let demand = Twist { linear_mps: cmd.linear_mps, angular_radps: cmd.angular_radps };
        let drive = saturate(demand, &self.geometry, &self.limits);
        if drive.refused {
            return ManualVerdict::RefusedNonFinite;
        }
        if self.mode != OperatingMode::Manual {
            self.enter(OperatingMode::Manual, ModeCause::ManualCommand, now_ns);
        }
        self.manual = Some(ManualHold { sender, source: cmd.source, expires_ns: stamp_ns + MANUAL_DEADMAN_NS, drive });
        self.changed = true;
        if drive.scale < 1.0 { ManualVerdict::Clamped } else { ManualVerdict::Accepted }
    }

    /// At the tick of `now_ns`: ends manual in paused when the next tick would come after the
    /// hold's expiry, so the wheels get zero before it. True when it did.
    pub fn deadman(&mut self, now_ns: u64) -> bool {
        let expired = self.mode == OperatingMode::Manual
            && self.manual.is_none_or(|h| now_ns.saturating_add(self.period_ns) > h.expires_ns);
        if expired {
            self.enter(OperatingMode::Paused, ModeCause::Deadman, now_ns);
            self.record.deadman_stops += 1;
        }
        expired
    }

    /// The controller's found flag after a seeking tick: seeking and found follow it.
    pub fn controller_found(&mut self, found: bool, now_ns: u64) {
        match (self.mode, found) {
            (OperatingMode::Seeking, true) => self.enter(OperatingMode::Found, ModeCause::SourceFound, now_ns),
            (OperatingMode::Found, false) => self.enter(OperatingMode::Seeking, ModeCause::SourceLost, now_ns),
            _ => {}
        }
    }

    /// The command of a tick at `now_ns` while not seeking: the manual path's (through the
    /// controller's limits, flagged SATURATED when clamped), else zero flagged STOPPED.
    pub fn command(&self, now_ns: u64) -> WheelCommand {
        let mut c = WheelCommand::zeroed();
        c.t_tick_ns = now_ns;
        match self.manual.filter(|_| self.mode == OperatingMode::Manual) {
            Some(hold) => {
                let d = hold.drive;
                (c.left_radps, c.right_radps) = (d.wheels.left_radps, d.wheels.right_radps);
                (c.linear_mps, c.angular_radps) = (d.twist.linear_mps, d.twist.angular_radps);
                if d.scale < 1.0 {
                    c.flags.insert(CommandFlags::SATURATED);
                }
            }
            None => c.flags.insert(CommandFlags::STOPPED),
        }
        c
    }

    /// The record to publish (`seq` and `t_ns` are the publisher's).
    pub fn state(&self) -> ModeState {
        let mut s = self.record;
        (s.mode, s.cause, s.t_mode_ns) = (self.mode.code(), self.cause.code(), self.t_mode_ns);
        if let Some(hold) = self.manual.filter(|_| self.mode == OperatingMode::Manual) {
            s.manual_source = hold.source;
            (s.manual_linear_mps, s.manual_angular_radps) =
                (hold.drive.twist.linear_mps, hold.drive.twist.angular_radps);
        }
        s
    }

    /// True once after each change of the record (mode, request, manual hold).
    pub fn take_changed(&mut self) -> bool {
        std::mem::take(&mut self.changed)
    }

    fn enter(&mut self, mode: OperatingMode, cause: ModeCause, now_ns: u64) {
        if mode != OperatingMode::Manual {
            self.manual = None;
        }
        (self.mode, self.cause, self.t_mode_ns) = (mode, cause, now_ns);
        self.changed = true;
    }
}

/// The source code's name, for logs.
pub fn source_name(code: u32) -> &'static str {
    CommandSource::name_of(code)
}
