//! The operating modes' inputs take several publishers (docs/bus.md, QoS): the cli and the
//! ROS 2 process may both ask at once, and a fifth is refused with the service's name.

use lightseek_bus::{
    CommandSource, ManualCommand, ModeAction, ModeRequest, ModeState, OperatingMode, TopicPublisher, TopicSubscriber,
};
use lightseek_testkit::bus::{test_node as node, unique_names};
use lightseek_testkit::ok;

#[test]
fn four_requesters_reach_the_daemon_and_a_fifth_is_refused() {
    let n = unique_names("lightseek-test");
    let daemon = node("daemon");
    let requests = ok(TopicSubscriber::open(&daemon, n.mode_request()));
    let manual = ok(TopicSubscriber::open(&daemon, n.manual_cmd()));
    let tools: Vec<_> = (0..4).map(|i| node(&format!("tool{i}"))).collect();
    let req_pubs: Vec<_> = tools.iter().map(|t| ok(TopicPublisher::open(t, n.mode_request()))).collect();
    let cmd_pubs: Vec<_> = tools.iter().map(|t| ok(TopicPublisher::open(t, n.manual_cmd()))).collect();
    for (i, (r, c)) in req_pubs.iter().zip(&cmd_pubs).enumerate() {
        let id = 100 + i as u64;
        assert_eq!(ok(r.send(ModeRequest::new(ModeAction::Pause, CommandSource::Cli, id, 1))), 1, "own numbering");
        ok(c.send(ManualCommand::new(CommandSource::Ros2, 0.01 * i as f64, 0.0, 1)));
    }
    let mut ids = Vec::new();
    while let Some(r) = ok(requests.receive()) {
        ids.push(r.request_id);
    }
    ids.sort_unstable();
    assert_eq!(ids, [100, 101, 102, 103]);
    let mut speeds = 0;
    while ok(manual.receive()).is_some() {
        speeds += 1;
    }
    assert_eq!(speeds, 4);
    let fifth = node("tool4");
    let err = TopicPublisher::open(&fifth, n.mode_request()).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(err.contains("mode_request"), "a fifth requester is refused, naming the service: {err:?}");
}

#[test]
fn a_late_subscriber_gets_the_last_mode_with_the_daemons_next_record() {
    let n = unique_names("lightseek-test");
    let daemon = node("daemon");
    let modes = ok(TopicPublisher::open(&daemon, n.mode()));
    ok(modes.send(ModeState { mode: OperatingMode::Paused.code(), ..ModeState::zeroed() }));
    ok(modes.send(ModeState { mode: OperatingMode::Seeking.code(), ..ModeState::zeroed() }));
    let tool = node("status");
    let sub = ok(TopicSubscriber::open(&tool, n.mode()));
    // iceoryx2 hands the history over from the publisher's side when it next publishes (the
    // daemon does every 100 ms): then the newest old record comes first, then the new one.
    ok(modes.send(ModeState { mode: OperatingMode::Found.code(), ..ModeState::zeroed() }));
    let mut got = Vec::new();
    while let Some(m) = ok(sub.receive()) {
        got.push((m.seq, m.mode));
    }
    assert_eq!(got, [(2, OperatingMode::Seeking.code()), (3, OperatingMode::Found.code())], "history 1");
}
