//! The test's side of the lightseek bus (feature `bus`): services under a prefix no other
//! test uses, a node that leaves signals alone, ports opened with a panic that names the
//! service, and receiving with a timeout that wakes on the topic's events (no sleep loop).
//!
//! ```
//! use std::time::Duration;
//! use lightseek_bus::LightSample;
//! use lightseek_testkit::bus::{SubscriberExt, TestBus};
//!
//! let bus = TestBus::new("doc");
//! let light = bus.subscribe(bus.names().light());
//! let publisher = bus.publish(bus.names().light());
//! lightseek_testkit::ok(publisher.send(LightSample::zeroed()));
//! assert_eq!(light.next_within(Duration::from_secs(5)).map(|s| s.seq), Some(1));
//! ```

use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::names::Endpoint;
use lightseek_bus::{Ipc, ServiceNames, Topic, TopicPublisher, TopicSubscriber, create_node};

use crate::or_panic::OrPanic;
use crate::wait::Deadline;

/// The longest a receive helper sleeps in one `wait_events` before checking its deadline.
const WAKE_SLICE: Duration = Duration::from_millis(20);

/// Fresh names under `<base>-<pid>-<n>`, distinct across tests and processes sharing
/// `/dev/shm`: give the processes under test `--prefix <names.prefix()>`.
#[track_caller]
pub fn unique_names(base: &str) -> ServiceNames {
    ServiceNames::unique(base).or_panic(&format!("unique bus prefix from {base:?}"))
}

/// A node that leaves signal handling alone (a test must not install handlers).
#[track_caller]
pub fn test_node(name: &str) -> Node<Ipc> {
    create_node(name, SignalHandlingMode::Disabled).or_panic(&format!("bus node {name:?}"))
}

/// A subscriber on `endpoint`; panics naming the service.
#[track_caller]
pub fn subscriber<T: Topic>(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> TopicSubscriber<T> {
    TopicSubscriber::open(node, endpoint).or_panic(&format!("subscribe to {endpoint:?}"))
}

/// A publisher on `endpoint`; panics naming the service.
#[track_caller]
pub fn publisher<T: Topic>(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> TopicPublisher<T> {
    TopicPublisher::open(node, endpoint).or_panic(&format!("publish on {endpoint:?}"))
}

/// A unique prefix and a node: open the subscribers before starting a process, so nothing
/// it publishes is missed. Dropping it (with its ports) removes the services.
pub struct TestBus {
    names: ServiceNames,
    node: Node<Ipc>,
}

impl TestBus {
    /// Names under a unique prefix from `base`, and a node named `<base>-test`.
    #[track_caller]
    pub fn new(base: &str) -> Self {
        Self { names: unique_names(base), node: test_node(&format!("{base}-test")) }
    }

    /// The service names.
    pub fn names(&self) -> &ServiceNames {
        &self.names
    }

    /// The prefix, for `--prefix`.
    pub fn prefix(&self) -> &str {
        self.names.prefix()
    }

    /// The node, to open ports with other options.
    pub fn node(&self) -> &Node<Ipc> {
        &self.node
    }

    /// A subscriber on `endpoint` (e.g. `bus.names().light()`).
    #[track_caller]
    pub fn subscribe<T: Topic>(&self, endpoint: &Endpoint<T>) -> TopicSubscriber<T> {
        subscriber(&self.node, endpoint)
    }

    /// A publisher on `endpoint`.
    #[track_caller]
    pub fn publish<T: Topic>(&self, endpoint: &Endpoint<T>) -> TopicPublisher<T> {
        publisher(&self.node, endpoint)
    }
}

/// Receiving in tests: a receive error is the test's failure (it panics naming the
/// service); waiting wakes on the topic's events and ends at the timeout.
pub trait SubscriberExt<T> {
    /// Every sample buffered now, without waiting.
    fn drain(&self) -> Vec<T>;
    /// The next sample within `timeout`.
    fn next_within(&self, timeout: Duration) -> Option<T>;
    /// The first sample within `timeout` that satisfies `pred` (the others are consumed).
    fn first_where(&self, timeout: Duration, pred: impl FnMut(&T) -> bool) -> Option<T>;
    /// The newest sample satisfying `pred` among those buffered when the first one arrived
    /// (for state records, where only the latest counts).
    fn latest_where(&self, timeout: Duration, pred: impl FnMut(&T) -> bool) -> Option<T>;
    /// Samples until `n` arrived or `timeout` passed (fewer then: check the length).
    fn collect_n(&self, n: usize, timeout: Duration) -> Vec<T>;
}

fn receive<T: Topic>(sub: &TopicSubscriber<T>) -> Option<T> {
    sub.receive().or_panic("receive")
}

fn wait<T: Topic>(sub: &TopicSubscriber<T>, deadline: &Deadline) {
    // What woke it does not matter: the caller receives and checks its deadline.
    let _events = sub.wait_events(deadline.remaining().min(WAKE_SLICE)).or_panic("wait for events");
}

impl<T: Topic> SubscriberExt<T> for TopicSubscriber<T> {
    fn drain(&self) -> Vec<T> {
        std::iter::from_fn(|| receive(self)).collect()
    }

    fn next_within(&self, timeout: Duration) -> Option<T> {
        self.first_where(timeout, |_| true)
    }

    fn first_where(&self, timeout: Duration, mut pred: impl FnMut(&T) -> bool) -> Option<T> {
        let deadline = Deadline::after(timeout);
        loop {
            while let Some(s) = receive(self) {
                if pred(&s) {
                    return Some(s);
                }
            }
            if deadline.passed() {
                return None;
            }
            wait(self, &deadline);
        }
    }

    fn latest_where(&self, timeout: Duration, mut pred: impl FnMut(&T) -> bool) -> Option<T> {
        let deadline = Deadline::after(timeout);
        loop {
            let found = self.drain().into_iter().filter(|s| pred(s)).last();
            if found.is_some() {
                return found;
            }
            if deadline.passed() {
                return None;
            }
            wait(self, &deadline);
        }
    }

    fn collect_n(&self, n: usize, timeout: Duration) -> Vec<T> {
        let deadline = Deadline::after(timeout);
        let mut got = Vec::new();
        loop {
            while got.len() < n
                && let Some(s) = receive(self)
            {
                got.push(s);
            }
            if got.len() >= n || deadline.passed() {
                return got;
            }
            wait(self, &deadline);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_bus::{Health, HealthState, LightSample, ProcessKind};

    fn light(value: f64) -> LightSample {
        LightSample { value, ..LightSample::zeroed() }
    }

    #[test]
    fn prefixes_are_unique_and_ports_connect() {
        let bus = TestBus::new("testkit");
        assert_ne!(bus.prefix(), TestBus::new("testkit").prefix());
        assert!(bus.prefix().starts_with("testkit-"));
        let sub = bus.subscribe(bus.names().light());
        let other = test_node("testkit-other");
        let pub_ = publisher(&other, bus.names().light());
        assert!(sub.next_within(Duration::from_millis(20)).is_none());
        crate::ok(pub_.send(light(1.0)));
        crate::ok(pub_.send(light(2.0)));
        assert_eq!(sub.drain().iter().map(|s| s.value).collect::<Vec<_>>(), [1.0, 2.0]);
    }

    #[test]
    fn waiting_wakes_on_a_sample_from_another_thread() {
        let bus = TestBus::new("testkit-wake");
        let sub = bus.subscribe(bus.names().light());
        let prefix = bus.prefix().to_owned();
        let sender = std::thread::spawn(move || {
            let names = crate::ok(ServiceNames::new(&prefix));
            let node = test_node("testkit-sender");
            let p = publisher(&node, names.light());
            for i in 0..3 {
                std::thread::sleep(Duration::from_millis(30));
                crate::ok(p.send(light(f64::from(i))));
            }
            std::thread::sleep(Duration::from_millis(200));
        });
        let got = sub.collect_n(3, Duration::from_secs(10));
        assert_eq!(got.iter().map(|s| s.seq).collect::<Vec<_>>(), [1, 2, 3]);
        drop(sender.join());
    }

    #[test]
    fn first_and_latest_where_pick_their_match() {
        let bus = TestBus::new("testkit-where");
        let sub = bus.subscribe(bus.names().health(ProcessKind::Sim));
        let p = bus.publish(bus.names().health(ProcessKind::Sim));
        for state in [HealthState::Starting, HealthState::Running, HealthState::Running] {
            crate::ok(p.send(Health::new(ProcessKind::Sim, state)));
        }
        let running = |h: &Health| h.health_state() == Some(HealthState::Running);
        assert_eq!(sub.first_where(Duration::from_secs(5), running).map(|h| h.seq), Some(2));
        assert_eq!(sub.latest_where(Duration::from_secs(5), running).map(|h| h.seq), Some(3));
        assert!(sub.latest_where(Duration::from_millis(30), running).is_none());
    }
}
