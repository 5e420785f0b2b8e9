//! Fault exploration on the harness: a run without faults holds every invariant, a synthetic
//! violation is caught, a seed reruns to the same verdict, shrinking keeps the failure and
//! drops what does not matter.
#![allow(clippy::unwrap_used)]

use lightseek_bus::{EscTelemetry, TelemetryFlags, WheelCommand};
use lightseek_harness::explore::{Explorer, Invariant, Schedule, shrink};
use lightseek_sim::Preset;

fn explorer(duration_s: f64) -> Explorer {
    Explorer::new(Preset::load("tb3").unwrap(), duration_s)
}

#[test]
fn a_mission_without_faults_holds_every_invariant() {
    let e = explorer(20.0);
    let v = e.run(7, &Schedule::default()).unwrap();
    assert!(v.passed(), "{:?}", v.violations);
    // Every step checks the device; the seeking is judged once at the end.
    assert!(v.checks[0] > v.polls / 2, "{:?} checks in {} polls", v.checks, v.polls);
    assert_eq!(v.checks[4], 1, "seeking judged once");
}

#[test]
fn synthetic_violations_are_caught_each_by_its_invariant() {
    let e = explorer(10.0);
    let mut fed = false;
    let v = e
        .run_with(3, &Schedule::default(), |stack, checker| {
            if !fed && stack.t_s() > 5.0 {
                fed = true;
                let mut c = WheelCommand::zeroed();
                c.linear_mps = f64::NAN;
                checker.check_command(stack.now_ns(), &c);
                let mut t = EscTelemetry::zeroed();
                t.flags.insert(TelemetryFlags::SOURCE_FOUND);
                checker.check_telemetry(stack.now_ns(), &t, || 1.5);
            }
        })
        .unwrap();
    let kinds: Vec<Invariant> = v.violations.iter().map(|x| x.invariant).collect();
    assert_eq!(kinds, [Invariant::Limits, Invariant::FoundNearLamp], "{:?}", v.violations);
}

#[test]
fn faults_the_stack_handles_pass_and_each_is_counted() {
    let e = explorer(25.0);
    let s = Schedule::parse("3:garbage:0.5,4.5:nan:0.5,6:kill-daemon:1,8:motor-crc:0.3,9.5:stall-light:0.6").unwrap();
    let v = e.run(11, &s).unwrap();
    assert!(v.passed(), "{:?}", v.violations);
    // garbage, nan, the daemon's death, crc and the stalled light: five counters judged.
    assert_eq!((v.checks[3], v.voided), (5, 0));
    assert!(v.checks[1] > 0, "zero windows judged");
}

#[test]
fn a_seed_reruns_to_the_same_schedule_and_verdict() {
    let mut e = explorer(20.0);
    e.generate.quiet_tail_s = 10.0;
    let a = e.run_seed(42).unwrap();
    let b = e.run_seed(42).unwrap();
    assert_eq!(a.schedule, b.schedule);
    assert_eq!(a.schedule, e.schedule(42));
    assert_eq!((a.violations.clone(), a.checks, a.polls), (b.violations, b.checks, b.polls));
    assert_ne!(e.schedule(42), e.schedule(43));
}

#[test]
fn shrinking_keeps_the_broken_invariant_and_drops_the_rest() {
    // A found radius of zero makes any SOURCE_FOUND a violation: the robot finds the lamp
    // (at ~46 s) whatever these early faults, so the fault-free schedule is the minimal one.
    let mut e = explorer(60.0);
    e.found_radius_m = Some(0.0);
    let s = Schedule::parse("3:garbage:0.4,5:kill-driver:0.5,7:jitter@5:1").unwrap();
    let failing = e.run(1, &s).unwrap();
    assert_eq!(failing.violations.first().map(|v| v.invariant), Some(Invariant::FoundNearLamp));
    let shrunk = shrink(&e, &failing, 20).unwrap();
    assert_eq!(shrunk.invariant, Invariant::FoundNearLamp);
    assert!(shrunk.verdict.schedule.items.is_empty(), "{}", shrunk.verdict.schedule);
    assert!(shrunk.runs <= 4, "{} runs", shrunk.runs);
}

#[test]
fn the_bounds_follow_the_safety_chain_and_the_frozen_timer() {
    // Found by exploration, both failed before the requirements knew them: a sensor lost
    // while the bridge is dead is stopped by the OpenCR's heartbeat (600 ms), not the daemon
    // (250 ms); a replug during a freeze shows the daemon a new value, so its frozen timer
    // starts again.
    let e = explorer(60.0);
    let bridge_dead = e.run(1060, &Schedule::parse("39.6:kill-bridge:0.571,39.733:drop:0.298").unwrap()).unwrap();
    assert!(bridge_dead.passed(), "{:?}", bridge_dead.violations);
    let replug = e.run(1456, &Schedule::parse("7.804:freeze:6.177,11.487:disconnect:0.48").unwrap()).unwrap();
    assert!(replug.passed(), "{:?}", replug.violations);
    // The freeze's stretch from the replug to its end is still judged.
    assert!(replug.checks[1] > 0, "{:?}", replug.checks);
}
