//! Node creation and service lifetime.

use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{Config, SignalHandlingMode};
use lightseek_bus::node::{NodeError, data_service_exists, event_service_exists};
use lightseek_bus::{ProcessKind, TopicPublisher, TopicSubscriber, create_node, create_waitset};

use lightseek_testkit::bus::{test_node as node, unique_names};
use lightseek_testkit::process::{Output, Spawn};
use lightseek_testkit::{ok, try_wait_until};

#[test]
fn services_disappear_when_their_nodes_are_dropped() {
    let n = unique_names("lightseek-test");
    let cfg = Config::global_config();
    assert!(!ok(data_service_exists(cfg, n.light())));
    {
        let a = node("a");
        let b = node("b");
        let _p = ok(TopicPublisher::open(&a, n.light()));
        let _s = ok(TopicSubscriber::open(&b, n.light()));
        let _h = ok(TopicPublisher::open(&a, n.health(ProcessKind::Sim)));
        assert!(ok(data_service_exists(cfg, n.light())));
        assert!(ok(event_service_exists(cfg, n.light())));
        assert!(ok(data_service_exists(cfg, n.health(ProcessKind::Sim))));
        assert!(!ok(data_service_exists(cfg, n.wheel_cmd())));
    }
    assert!(!ok(data_service_exists(cfg, n.light())));
    assert!(!ok(event_service_exists(cfg, n.light())));
    assert!(!ok(data_service_exists(cfg, n.health(ProcessKind::Sim))));
}

#[test]
fn node_names_are_checked() {
    assert!(create_node("lightseekd", SignalHandlingMode::Disabled).is_ok());
    let bad = create_node(&"n".repeat(1000), SignalHandlingMode::Disabled);
    match bad {
        Err(e @ NodeError::InvalidName { .. }) => assert!(e.to_string().contains("nnnn")),
        other => panic!("expected InvalidName, got {other:?}"),
    }
}

#[test]
fn waitset_can_be_created() {
    let ws = ok(create_waitset(SignalHandlingMode::Disabled));
    assert!(ws.is_empty());
}

/// Environment variable that turns [`child_publisher_killed_by_parent`] into the child.
const CHILD_PREFIX_ENV: &str = "LIGHTSEEK_BUS_TEST_CHILD_PREFIX";

/// Child side of [`a_killed_publisher_is_reported_dead_and_its_slot_is_freed`]: publishes
/// one sample, prints a ready token, then blocks until killed. Ignored unless started by the parent.
#[test]
#[ignore = "helper process for a_killed_publisher_is_reported_dead_and_its_slot_is_freed"]
fn child_publisher_killed_by_parent() {
    let Ok(prefix) = std::env::var(CHILD_PREFIX_ENV) else {
        return;
    };
    let names = ok(lightseek_bus::ServiceNames::new(&prefix));
    let n = node("doomed");
    let publisher = ok(TopicPublisher::open(&n, names.light()));
    ok(publisher.send(lightseek_bus::LightSample::zeroed()));
    // The harness prints "test <name> ... " without a newline first, so the parent looks
    // for the token anywhere in a line.
    println!("LIGHTSEEK_CHILD_READY");
    let mut line = String::new();
    // Blocks until SIGKILL; an error (stdin gone) ends the helper just the same.
    drop(std::io::stdin().read_line(&mut line));
}

#[test]
fn a_killed_publisher_is_reported_dead_and_its_slot_is_freed() {
    let n = unique_names("lightseek-test");
    let rx = node("rx");
    let sub = ok(TopicSubscriber::open(&rx, n.light()));

    let mut child = Spawn::path(ok(std::env::current_exe()))
        .args(["--exact", "node::child_publisher_killed_by_parent", "--ignored", "--nocapture", "--test-threads=1"])
        .env(CHILD_PREFIX_ENV, n.prefix())
        .stdin_piped()
        .stderr(Output::Null)
        .spawn();
    // The wait ends at the token or at the child's exit; the bound only guards a hang.
    let token = "LIGHTSEEK_CHILD_READY";
    try_wait_until(Duration::from_secs(60), Duration::from_millis(2), || {
        child.stdout_text().contains(token) || !child.is_running()
    });
    assert!(child.stdout_text().contains(token), "child publisher never became ready");
    let e = ok(sub.take_events());
    assert_eq!((e.publisher_connected, e.samples_sent), (1, 1), "{e:?}");

    child.kill(); // SIGKILL: no destructors, the node is left behind dead

    // The slot is still taken by the dead publisher until someone cleans up; opening the
    // service (as a restarted driver would) does that and then succeeds.
    let restarted = node("restarted");
    let replacement = TopicPublisher::open(&restarted, n.light());
    assert!(replacement.is_ok(), "{:?}", replacement.err());
    let e = ok(sub.take_events());
    assert_eq!(e.publisher_dead, 1, "{e:?}");
    assert!(e.publisher_gone());
}
