//! The mode machine alone (docs/operating.md): the request table, row by row, from every
//! mode, and the manual path's verdicts.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_bus::{
    CommandFlags, CommandSource, ManualCommand, ModeAction, ModeCause, ModeRequest, OperatingMode, RequestResult,
};
use lightseek_tb3::{DiffDriveGeometry, DriveLimits};
use lightseekd::{Effect, ManualVerdict, ModeMachine, StartMode};

const MS: u64 = 1_000_000;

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
            m.manual(100 * MS, &ManualCommand::new(CommandSource::Ros2, 0.1, 0.0, 100 * MS));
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
    assert_eq!(m.manual(100 * MS, &cmd(f64::NAN, 0.0, 100 * MS)), ManualVerdict::RefusedNonFinite);
    assert_eq!(m.manual(100 * MS, &cmd(0.0, f64::NEG_INFINITY, 100 * MS)), ManualVerdict::RefusedNonFinite);
    assert_eq!(m.manual(600 * MS, &cmd(0.1, 0.0, 100 * MS)), ManualVerdict::RefusedStale);
    assert_eq!(m.mode(), OperatingMode::Seeking, "refused commands take nothing over");
    assert_eq!(m.manual(600 * MS, &cmd(0.1, 0.2, 590 * MS)), ManualVerdict::Accepted);
    assert_eq!((m.mode(), m.cause()), (OperatingMode::Manual, ModeCause::ManualCommand));
    let c = m.command(600 * MS);
    assert_eq!((c.linear_mps, c.angular_radps, c.flags), (0.1, 0.2, CommandFlags::NONE));
    let other = ManualCommand::new(CommandSource::Cli, 0.0, 0.0, 600 * MS);
    assert_eq!(m.manual(600 * MS, &other), ManualVerdict::RefusedOtherSource);
    assert_eq!(m.manual(610 * MS, &cmd(3.0, 0.0, 610 * MS)), ManualVerdict::Clamped);
    assert!(m.command(610 * MS).flags.contains(CommandFlags::SATURATED));
    // Stamp 0 (none) or from the future: the hold runs from the arrival.
    assert_eq!(m.manual(620 * MS, &cmd(0.05, 0.0, 0)), ManualVerdict::Accepted);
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
