//! The `--faults` SPEC: parsing, errors naming the item, activity windows, start events.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_tb3_sim::faults::{Fault, FaultClock, FaultKind, FaultPlan, FaultSpecError};

#[test]
fn parses_every_kind_in_start_order() {
    let spec = "9:motor-wrong-id:1, 1:garbage:1,2:drop:0.5,3:freeze:2,4:nan:1,5:disconnect:1.5,6:reset:0,7:motor-crc:1,8:motor-silent:0.25";
    let plan = FaultPlan::parse(spec).expect("valid");
    let kinds: Vec<FaultKind> = plan.faults().iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [
            FaultKind::Garbage,
            FaultKind::Drop,
            FaultKind::Freeze,
            FaultKind::Nan,
            FaultKind::Disconnect,
            FaultKind::Reset,
            FaultKind::MotorCrc,
            FaultKind::MotorSilent,
            FaultKind::MotorWrongId,
        ]
    );
    assert_eq!(plan.faults()[4], Fault { kind: FaultKind::Disconnect, start_s: 5.0, duration_s: 1.5 });
    let plan = FaultPlan::parse("2:motor-status-error:0.5").expect("valid");
    assert_eq!(plan.faults(), [Fault { kind: FaultKind::MotorStatusError, start_s: 2.0, duration_s: 0.5 }]);
    assert_eq!(FaultPlan::parse("").expect("empty"), FaultPlan::default());
}

#[test]
fn windows_are_half_open() {
    let plan = FaultPlan::parse("1:garbage:1").expect("valid");
    assert!(!plan.active(FaultKind::Garbage, 0.999));
    assert!(plan.active(FaultKind::Garbage, 1.0));
    assert!(plan.active(FaultKind::Garbage, 1.999));
    assert!(!plan.active(FaultKind::Garbage, 2.0));
    assert!(!plan.active(FaultKind::Nan, 1.5));
}

#[test]
fn each_fault_starts_once() {
    let mut clock = FaultClock::new(FaultPlan::parse("1:reset:0,1:nan:1,3:drop:1").expect("valid"));
    assert_eq!(clock.starting(0.5), None);
    let at_1: Vec<FaultKind> = std::iter::from_fn(|| clock.starting(1.0)).map(|f| f.kind).collect();
    assert_eq!(at_1, [FaultKind::Reset, FaultKind::Nan]);
    assert_eq!(clock.starting(2.0), None);
    assert_eq!(clock.starting(10.0).map(|f| f.kind), Some(FaultKind::Drop));
    assert_eq!(clock.starting(11.0), None);
}

type Check = fn(&FaultSpecError) -> bool;

#[test]
fn errors_name_the_item_and_what_is_wrong() {
    let cases: [(&str, Check, &str); 6] = [
        ("1:garbage", |e| matches!(e, FaultSpecError::Shape { index: 1, .. }), "T:kind:DUR"),
        ("1:garbage:1,x:nan:1", |e| matches!(e, FaultSpecError::Start { index: 2, .. }), "start `x`"),
        ("1:garbage:-1", |e| matches!(e, FaultSpecError::Duration { index: 1, .. }), "duration `-1`"),
        ("1:nan:0", |e| matches!(e, FaultSpecError::ZeroDuration { index: 1, .. }), "must be > 0 for `nan`"),
        ("1:smoke:1", |e| matches!(e, FaultSpecError::Kind { index: 1, .. }), "unknown fault kind `smoke`"),
        ("inf:drop:1", |e| matches!(e, FaultSpecError::Start { index: 1, .. }), "start `inf`"),
    ];
    for (spec, is, text) in cases {
        let e = FaultPlan::parse(spec).expect_err(spec);
        assert!(is(&e), "{spec}: {e:?}");
        let msg = e.to_string();
        assert!(msg.contains(text), "{spec}: {msg}");
    }
    let msg = FaultPlan::parse("1:smoke:1").expect_err("bad").to_string();
    assert!(msg.contains("garbage") && msg.contains("motor-wrong-id"), "lists the kinds: {msg}");
}
