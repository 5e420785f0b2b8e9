//! The mode machine alone (docs/operating.md): the request table, row by row, from every
//! mode, and the manual path's verdicts.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_bus::{
    CommandFlags, CommandSource, ManualCommand, ModeAction, ModeCause, ModeRequest, OperatingMode, RequestResult,
};
use lightseek_daemon::{Effect, ManualVerdict, ModeMachine, StartMode};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits};

const MS: u64 = 1_000_000;
/// Two senders' bus identities (publisher ids).
const ROS2: u128 = 0x2002;
const CLI: u128 = 0x1001;

fn machine(start: StartMode) -> ModeMachine {
    ModeMachine::new(start, DiffDriveGeometry::default(), DriveLimits::default(), 10 * MS, 0)
}

/// A machine in `mode` at 100 ms.
fn in_mode(mode: OperatingMode) -> ModeMachine {
    let mut m = machine(StartMode::Paused);
    match mode {
        OperatingMode::Paused => {}
        OperatingMode::Seeking => {
            let effect = m.request(100 * MS, &ModeRequest::new(ModeAction::Start, CommandSource::Test, 1, 0));
            assert_eq!(effect, Effect::RestartController);
        }
        OperatingMode::Found => {
            let effect = m.request(100 * MS, &ModeRequest::new(ModeAction::Start, CommandSource::Test, 1, 0));
            assert_eq!(effect, Effect::RestartController);
            m.controller_found(true, 100 * MS);
        }
        OperatingMode::Manual => {
            m.manual(100 * MS, ROS2, &ManualCommand::new(CommandSource::Ros2, 0.1, 0.0, 100 * MS));
        }
    }
    assert_eq!(m.mode(), mode);
    m
}

#[test]
fn the_request_table_of_docs_operating_md() {
    use ModeAction::{Pause, Resume, Start};
    use OperatingMode::{Found, Manual, Paused, Seeking};
    use RequestResult::{Accepted, Unchanged};
    let restart = Effect::RestartController;
    let none = Effect::None;
    let table = [
        (Start, Paused, Seeking, Accepted, restart),
        (Start, Seeking, Seeking, Accepted, restart),
        (Start, Found, Seeking, Accepted, restart),
        (Start, Manual, Seeking, Accepted, restart),
        (Pause, Paused, Paused, Unchanged, none),
        (Pause, Seeking, Paused, Accepted, none),
        (Pause, Found, Paused, Accepted, none),
        (Pause, Manual, Paused, Accepted, none),
        (Resume, Paused, Seeking, Accepted, restart),
        (Resume, Seeking, Seeking, Unchanged, none),
        (Resume, Found, Found, Unchanged, none),
        (Resume, Manual, Seeking, Accepted, restart),
    ];
    for (action, from, to, result, effect) in table {
        let mut m = in_mode(from);
        let got = m.request(200 * MS, &ModeRequest::new(action, CommandSource::Cli, 9, 0));
        let s = m.state();
        let row = format!("{action:?} from {from:?}");
        assert_eq!((m.mode(), got), (to, effect), "{row}");
        assert_eq!((s.request_id, s.request_result, s.request_source), (9, result.code(), 1), "{row}");
        if result == Accepted {
            assert_eq!((m.cause(), s.t_mode_ns), (ModeCause::Request, 200 * MS), "{row}");
        }
        assert_eq!(s.manual_source, 0, "{row}: only manual has a source");
    }
}

#[test]
fn found_follows_the_controller_and_only_while_seeking() {
    let mut m = in_mode(OperatingMode::Seeking);
    m.controller_found(true, 300 * MS);
    assert_eq!((m.mode(), m.cause()), (OperatingMode::Found, ModeCause::SourceFound));
    m.controller_found(false, 400 * MS);
    assert_eq!((m.mode(), m.cause()), (OperatingMode::Seeking, ModeCause::SourceLost));
    let mut p = machine(StartMode::Paused);
    p.controller_found(true, 300 * MS);
    assert_eq!(p.mode(), OperatingMode::Paused);
}

#[test]
fn each_manual_verdict_and_the_command_it_gives() {
    let mut m = machine(StartMode::Seeking);
    let cmd = |v, w, t| ManualCommand::new(CommandSource::Ros2, v, w, t);
    assert_eq!(m.manual(100 * MS, ROS2, &cmd(f64::NAN, 0.0, 100 * MS)), ManualVerdict::RefusedNonFinite);
    assert_eq!(m.manual(100 * MS, ROS2, &cmd(0.0, f64::NEG_INFINITY, 100 * MS)), ManualVerdict::RefusedNonFinite);
    assert_eq!(m.manual(600 * MS, ROS2, &cmd(0.1, 0.0, 100 * MS)), ManualVerdict::RefusedStale);
    assert_eq!(m.mode(), OperatingMode::Seeking, "refused commands take nothing over");
    assert_eq!(m.manual(600 * MS, ROS2, &cmd(0.1, 0.2, 590 * MS)), ManualVerdict::Accepted);
    assert_eq!((m.mode(), m.cause()), (OperatingMode::Manual, ModeCause::ManualCommand));
    let c = m.command(600 * MS);
    assert_eq!((c.linear_mps, c.angular_radps, c.flags), (0.1, 0.2, CommandFlags::NONE));
    let other = ManualCommand::new(CommandSource::Cli, 0.0, 0.0, 600 * MS);
    assert_eq!(m.manual(600 * MS, CLI, &other), ManualVerdict::RefusedOtherSource);
    assert_eq!(m.manual(610 * MS, ROS2, &cmd(3.0, 0.0, 610 * MS)), ManualVerdict::Clamped);
    assert!(m.command(610 * MS).flags.contains(CommandFlags::SATURATED));
    // Stamp 0 (none) or from the future: the hold runs from the arrival.
    assert_eq!(m.manual(620 * MS, ROS2, &cmd(0.05, 0.0, 0)), ManualVerdict::Accepted);
    assert!(!m.deadman(1_100 * MS), "1.11 s is before 620 + 500 ms");
    assert!(m.deadman(1_111 * MS), "the next tick (1.121 s) would be past the hold");
    assert_eq!((m.mode(), m.cause()), (OperatingMode::Paused, ModeCause::Deadman));
    let c = m.command(1_111 * MS);
    assert!(c.is_zero_speed() && c.flags.contains(CommandFlags::STOPPED));
    let s = m.state();
    let counts = (s.manual_accepted, s.manual_refused, s.manual_clamped, s.deadman_stops);
    assert_eq!(counts, (3, 4, 1, 1));
    assert!(!m.deadman(2_000 * MS), "the deadman fires once");
}

#[test]
fn a_pause_latches_manual_out_until_the_teleop_is_silent_for_the_deadman_time() {
    let mut m = in_mode(OperatingMode::Manual);
    let cmd = |t| ManualCommand::new(CommandSource::Ros2, 0.1, 0.0, t);
    // A pause while the teleop streams at 10 Hz (heard last at 100 ms): every command after
    // it is refused.
    assert_eq!(m.request(150 * MS, &ModeRequest::new(ModeAction::Pause, CommandSource::Cli, 2, 0)), Effect::None);
    for k in 2..=10 {
        assert_eq!(m.manual(k * 100 * MS, ROS2, &cmd(k * 100 * MS)), ManualVerdict::RefusedPaused, "at {k}00 ms");
        assert_eq!(m.mode(), OperatingMode::Paused);
        assert!(m.command(k * 100 * MS).is_zero_speed());
    }
    // The last refused one (1.0 s) pushed the latch to 1.5 s: 1.49 s is still refused and pushes it on.
    assert!(m.pause_latched(1_499 * MS) && !m.pause_latched(1_500 * MS));
    assert_eq!(m.manual(1_490 * MS, ROS2, &cmd(1_490 * MS)), ManualVerdict::RefusedPaused);
    assert!(m.pause_latched(1_989 * MS) && !m.pause_latched(1_990 * MS));
    // Silent for 0.5 s: a new command takes over again.
    assert_eq!(m.manual(1_990 * MS, ROS2, &cmd(1_990 * MS)), ManualVerdict::Accepted);
    assert_eq!(m.mode(), OperatingMode::Manual);
    assert_eq!((m.refusals().paused, m.state().manual_refused), (10, 10));
}

#[test]
fn a_pause_latches_even_when_already_paused_and_start_or_resume_clears_it() {
    let cmd = |t| ManualCommand::new(CommandSource::Ros2, 0.1, 0.0, t);
    let mut m = machine(StartMode::Paused);
    let pause = ModeRequest::new(ModeAction::Pause, CommandSource::Cli, 1, 0);
    // A teleop silent for 0.5 s before the pause is not latched out: it takes over at once.
    assert_eq!(m.request(100 * MS, &pause), Effect::None);
    assert_eq!(m.state().request_result, RequestResult::Unchanged.code());
    assert_eq!(m.manual(110 * MS, ROS2, &cmd(110 * MS)), ManualVerdict::Accepted);
    // Paused again by the deadman; a pause then (heard last 0.59 s ago) latches nothing.
    assert!(m.deadman(605 * MS));
    assert_eq!(m.request(700 * MS, &pause), Effect::None);
    assert_eq!(m.state().request_result, RequestResult::Unchanged.code());
    assert!(!m.pause_latched(700 * MS), "heard last at 110 ms: silent 0.59 s");
    // One heard 0.1 s before the pause is kept out.
    assert_eq!(m.manual(800 * MS, ROS2, &cmd(800 * MS)), ManualVerdict::Accepted);
    assert_eq!(m.request(900 * MS, &pause), Effect::None);
    assert!(m.pause_latched(1_299 * MS) && !m.pause_latched(1_300 * MS), "0.5 s after 800 ms");
    assert_eq!(m.manual(1_000 * MS, ROS2, &cmd(1_000 * MS)), ManualVerdict::RefusedPaused);
    for action in [ModeAction::Start, ModeAction::Resume] {
        assert_eq!(m.request(1_100 * MS, &pause), Effect::None);
        assert!(m.pause_latched(1_100 * MS));
        let restart = m.request(1_110 * MS, &ModeRequest::new(action, CommandSource::Cli, 2, 0));
        assert_eq!(restart, Effect::RestartController);
        let got = m.manual(1_120 * MS, ROS2, &cmd(1_120 * MS));
        assert_eq!(got, ManualVerdict::Accepted, "{action:?} clears the latch");
    }
}

#[test]
fn arbitration_is_by_sender_not_by_source_code_and_unknown_codes_are_refused() {
    let mut m = machine(StartMode::Seeking);
    // Two local tools, both sending as `cli`, interleaved at 10 Hz each.
    let (first, second) = (0xa1_u128, 0xb2_u128);
    for k in 1..=10_u64 {
        let t = k * 100 * MS;
        let v = ManualCommand::new(CommandSource::Cli, 0.1, 0.0, t);
        let w = ManualCommand::new(CommandSource::Cli, -0.1, 0.0, t + 5 * MS);
        assert_eq!(m.manual(t, first, &v), ManualVerdict::Accepted, "at {t}");
        assert_eq!(m.manual(t + 5 * MS, second, &w), ManualVerdict::RefusedOtherSource, "at {t}");
        assert_eq!(m.command(t + 5 * MS).linear_mps, 0.1, "the first holds: no sign flip");
    }
    assert_eq!(m.refusals().other_sender, 10);
    let mut bogus = ManualCommand::new(CommandSource::Cli, 0.1, 0.0, 1_100 * MS);
    bogus.source = 99;
    assert_eq!(m.manual(1_100 * MS, first, &bogus), ManualVerdict::RefusedUnknownSource);
    bogus.source = 0;
    assert_eq!(m.manual(1_100 * MS, first, &bogus), ManualVerdict::RefusedUnknownSource);
    assert_eq!((m.refusals().unknown_source, m.state().manual_refused), (2, 12));
    // Once the first's deadman ended manual, the second may take over.
    assert!(m.deadman(1_500 * MS));
    let w = ManualCommand::new(CommandSource::Cli, -0.1, 0.0, 1_600 * MS);
    assert_eq!(m.manual(1_600 * MS, second, &w), ManualVerdict::Accepted);
}

#[test]
fn a_command_too_old_to_reach_the_next_tick_is_stale_and_does_not_pause_a_seeking_robot() {
    // 10 ms ticks: stamped 491 ms before the tick, its hold would end before the next tick.
    let mut m = machine(StartMode::Seeking);
    let cmd = ManualCommand::new(CommandSource::Ros2, 0.1, 0.0, 109 * MS);
    assert_eq!(m.manual(600 * MS, ROS2, &cmd), ManualVerdict::RefusedStale);
    assert!(!m.deadman(600 * MS));
    assert_eq!(m.mode(), OperatingMode::Seeking, "still seeking");
    // Stamped 490 ms before: its hold reaches the next tick (610 ms), so it drives that tick.
    let cmd = ManualCommand::new(CommandSource::Ros2, 0.1, 0.0, 110 * MS);
    assert_eq!(m.manual(600 * MS, ROS2, &cmd), ManualVerdict::Accepted);
    assert!(!m.deadman(600 * MS), "the deadman does not fire at the tick that took it");
    assert_eq!(m.command(600 * MS).linear_mps, 0.1);
    assert!(m.deadman(610 * MS), "and fires at the next");
    assert_eq!(m.refusals().stale, 1);
}
