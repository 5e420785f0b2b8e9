//! One topic of the in-memory bus, with the iceoryx2 semantics the stack relies on
//! (docs/bus.md, crates/bus/src/qos.rs): one publisher that numbers its samples 1, 2, ...;
//! per-subscriber buffers that overflow by discarding the oldest sample (safe overflow); a
//! history (health: 1, control data: 0) handed to a subscriber that connects later; and the
//! event service's SAMPLE_SENT, PUBLISHER_DISCONNECTED (a clean stop) and PUBLISHER_DEAD (a
//! killed publisher, reported only once some node's dead-node scan finds it).
//!
//! Samples and events carry the virtual time at which a subscriber can see them (publish time
//! plus the drawn delivery delay); nothing is visible before then.

use std::collections::VecDeque;
use std::marker::PhantomData;

use lightseek_bus::{Drained, EventSummary, Latest, Topic};

/// A subscriber's handle on a [`MemTopic`].
#[derive(Debug)]
pub struct MemSubscriber<T> {
    index: usize,
    _topic: PhantomData<fn() -> T>,
}

impl<T> Clone for MemSubscriber<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for MemSubscriber<T> {}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum EventKind {
    Sent,
    Disconnected,
    Dead,
}

#[derive(Debug)]
struct Queue<T> {
    buffer_size: usize,
    /// (visible from, publisher id, sample).
    samples: VecDeque<(u64, u128, T)>,
    events: VecDeque<(u64, EventKind)>,
    overflowed: u64,
    connected: bool,
}

/// Whether the topic has a publisher.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Publisher {
    None,
    Alive,
    /// Killed; its departure is reported once a dead-node scan runs.
    Dead,
}

/// One topic: its publisher's state, history and each subscriber's queue.
#[derive(Debug)]
pub struct MemTopic<T: Topic> {
    queues: Vec<Queue<T>>,
    history: VecDeque<(u64, u128, T)>,
    history_size: usize,
    last_seq: u64,
    publisher: Publisher,
    /// The id of the publisher [`MemTopic::publish`] sends as: a new one at each
    /// [`MemTopic::open_publisher`], as iceoryx2's `UniquePublisherId` is per publisher port.
    publisher_id: u128,
    published: u64,
    /// A stalled bus: nothing becomes visible before this time ([`MemTopic::hold_until`]).
    held_until_ns: u64,
}

impl<T: Topic> Default for MemTopic<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Topic> MemTopic<T> {
    /// An empty topic with `T`'s QoS (history size).
    pub fn new() -> Self {
        MemTopic {
            queues: Vec::new(),
            history: VecDeque::new(),
            history_size: T::QOS.data.history_size,
            last_seq: 0,
            publisher: Publisher::None,
            publisher_id: 1,
            published: 0,
            held_until_ns: 0,
        }
    }

    /// Stalls the topic's deliveries (an exploration's stalled-bus fault): every sample and
    /// event not yet visible at `now_ns`, and every one published before `until_ns`, becomes
    /// visible at `until_ns` at the earliest, all at once, in publish order.
    pub fn hold_until(&mut self, now_ns: u64, until_ns: u64) {
        self.held_until_ns = self.held_until_ns.max(until_ns);
        let hold = |t: &mut u64| {
            if *t > now_ns {
                *t = (*t).max(until_ns);
            }
        };
        for q in &mut self.queues {
            q.samples.iter_mut().for_each(|(t, _, _)| hold(t));
            q.events.iter_mut().for_each(|(t, _)| hold(t));
        }
    }

    /// Connects a subscriber with the topic's default buffer; it gets the history.
    pub fn subscribe(&mut self) -> MemSubscriber<T> {
        self.subscribe_with_buffer(T::QOS.data.subscriber_buffer_size)
    }

    /// Connects a subscriber with `buffer_size` (a recorder asks for the maximum).
    pub fn subscribe_with_buffer(&mut self, buffer_size: usize) -> MemSubscriber<T> {
        let buffer_size = buffer_size.clamp(1, T::QOS.data.subscriber_max_buffer_size);
        let samples = self.history.iter().copied().collect();
        self.queues.push(Queue { buffer_size, samples, events: VecDeque::new(), overflowed: 0, connected: true });
        MemSubscriber { index: self.queues.len() - 1, _topic: PhantomData }
    }

    /// The subscriber's process is gone: nothing more is queued for it.
    pub fn unsubscribe(&mut self, sub: MemSubscriber<T>) {
        if let Some(q) = self.queues.get_mut(sub.index) {
            q.connected = false;
            q.samples.clear();
            q.events.clear();
        }
    }

    /// A publisher (re)starts: numbering goes on from 1 for a new publisher, as iceoryx2's
    /// does for a new process.
    pub fn open_publisher(&mut self) {
        self.publisher = Publisher::Alive;
        self.publisher_id += 1;
        self.last_seq = 0;
    }

    /// True while a live publisher is connected.
    pub fn has_publisher(&self) -> bool {
        self.publisher == Publisher::Alive
    }

    /// Publishes `value` with the next `seq`, visible to subscribers from `visible_ns`;
    /// returns the `seq`. SAMPLE_SENT goes to every listener at the same time.
    pub fn publish(&mut self, value: T, visible_ns: u64) -> u64 {
        self.publish_from(self.publisher_id, value, visible_ns)
    }

    /// [`MemTopic::publish`] by the publisher `publisher_id` (a topic with several publishers,
    /// as `manual_cmd`: [`MemTopic::receive_from`] hands the id to the subscriber).
    pub fn publish_from(&mut self, publisher_id: u128, mut value: T, visible_ns: u64) -> u64 {
        let visible_ns = visible_ns.max(self.held_until_ns);
        self.last_seq = self.last_seq.wrapping_add(1);
        value.set_seq(self.last_seq);
        self.published += 1;
        for q in self.queues.iter_mut().filter(|q| q.connected) {
            q.samples.push_back((visible_ns, publisher_id, value));
            if q.samples.len() > q.buffer_size {
                // Safe overflow: the oldest sample makes room.
                q.samples.pop_front();
                q.overflowed += 1;
            }
            q.events.push_back((visible_ns, EventKind::Sent));
        }
        if self.history_size > 0 {
            self.history.push_back((visible_ns, publisher_id, value));
            while self.history.len() > self.history_size {
                self.history.pop_front();
            }
        }
        self.last_seq
    }

    /// `seq` of the last sample published (0 before the first).
    pub fn last_seq(&self) -> u64 {
        self.last_seq
    }

    /// Samples published in all.
    pub fn published(&self) -> u64 {
        self.published
    }

    /// The publisher stopped cleanly: PUBLISHER_DISCONNECTED at `visible_ns`.
    pub fn close_publisher(&mut self, visible_ns: u64) {
        if self.publisher == Publisher::Alive {
            self.publisher = Publisher::None;
            self.push_event(visible_ns, EventKind::Disconnected);
        }
    }

    /// The publisher's process was killed: nothing is reported until a dead-node scan.
    pub fn kill_publisher(&mut self) {
        if self.publisher == Publisher::Alive {
            self.publisher = Publisher::Dead;
        }
    }

    /// A dead-node scan at `visible_ns`: a killed publisher is cleaned up and PUBLISHER_DEAD
    /// goes to every listener; returns how many dead publishers it found (0 or 1).
    pub fn scan_dead(&mut self, visible_ns: u64) -> u64 {
        if self.publisher != Publisher::Dead {
            return 0;
        }
        self.publisher = Publisher::None;
        self.push_event(visible_ns, EventKind::Dead);
        1
    }

    fn push_event(&mut self, visible_ns: u64, kind: EventKind) {
        let visible_ns = visible_ns.max(self.held_until_ns);
        for q in self.queues.iter_mut().filter(|q| q.connected) {
            q.events.push_back((visible_ns, kind));
        }
    }

    fn queue(&mut self, sub: MemSubscriber<T>) -> Option<&mut Queue<T>> {
        self.queues.get_mut(sub.index).filter(|q| q.connected)
    }

    /// Every sample visible at `now_ns` into `buf`, oldest first (as
    /// `TopicSubscriber::drain_into`: older ones that do not fit are dropped and counted).
    pub fn drain_into(&mut self, sub: MemSubscriber<T>, now_ns: u64, buf: &mut [T]) -> Drained {
        let Some(q) = self.queue(sub) else { return Drained::default() };
        let visible = q.samples.iter().take_while(|(t, _, _)| *t <= now_ns).count();
        let dropped = visible.saturating_sub(buf.len());
        let mut kept = 0;
        for (i, (_, _, v)) in q.samples.drain(..visible).enumerate() {
            if i >= dropped {
                buf[kept] = v;
                kept += 1;
            }
        }
        Drained { kept, dropped }
    }

    /// The oldest sample visible at `now_ns`, taken (as `TopicSubscriber::receive`).
    pub fn receive(&mut self, sub: MemSubscriber<T>, now_ns: u64) -> Option<T> {
        self.receive_from(sub, now_ns).map(|(_, v)| v)
    }

    /// [`MemTopic::receive`] with the id of the sample's publisher (as iceoryx2's sample
    /// header's `publisher_id`).
    pub fn receive_from(&mut self, sub: MemSubscriber<T>, now_ns: u64) -> Option<(u128, T)> {
        let q = self.queue(sub)?;
        if q.samples.front().is_none_or(|(t, _, _)| *t > now_ns) {
            return None;
        }
        q.samples.pop_front().map(|(_, id, v)| (id, v))
    }

    /// The newest sample visible at `now_ns`, taking the older ones with it (as
    /// `TopicSubscriber::receive_latest`).
    pub fn receive_latest(&mut self, sub: MemSubscriber<T>, now_ns: u64) -> Option<Latest<T>> {
        let q = self.queue(sub)?;
        let visible = q.samples.iter().take_while(|(t, _, _)| *t <= now_ns).count();
        let (_, _, value) = *q.samples.get(visible.checked_sub(1)?)?;
        q.samples.drain(..visible);
        Some(Latest { value, skipped: visible - 1 })
    }

    /// True if a sample is visible at `now_ns` (the bridge's poll of the shared memory).
    pub fn has_samples(&self, sub: MemSubscriber<T>, now_ns: u64) -> bool {
        self.queues.get(sub.index).is_some_and(|q| q.samples.front().is_some_and(|(t, _, _)| *t <= now_ns))
    }

    /// Drains the events visible at `now_ns`.
    pub fn take_events(&mut self, sub: MemSubscriber<T>, now_ns: u64) -> EventSummary {
        let mut summary = EventSummary::default();
        let Some(q) = self.queue(sub) else { return summary };
        while let Some(&(t, kind)) = q.events.front() {
            if t > now_ns {
                break;
            }
            q.events.pop_front();
            match kind {
                EventKind::Sent => summary.samples_sent += 1,
                EventKind::Disconnected => summary.publisher_disconnected += 1,
                EventKind::Dead => summary.publisher_dead += 1,
            }
        }
        summary
    }

    /// When the subscriber's next event becomes visible (a waiting listener wakes then).
    pub fn next_event_ns(&self, sub: MemSubscriber<T>) -> Option<u64> {
        self.queues.get(sub.index).filter(|q| q.connected).and_then(|q| q.events.front().map(|(t, _)| *t))
    }

    /// Samples this subscriber lost to a full buffer.
    pub fn overflowed(&self, sub: MemSubscriber<T>) -> u64 {
        self.queues.get(sub.index).map_or(0, |q| q.overflowed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lightseek_bus::{Health, LightSample, WheelCommand};

    fn light(value: f64) -> LightSample {
        let mut s = LightSample::zeroed();
        s.value = value;
        s
    }

    #[test]
    fn samples_are_numbered_and_invisible_until_delivered() {
        let mut t = MemTopic::<LightSample>::new();
        t.open_publisher();
        let sub = t.subscribe();
        assert_eq!(t.publish(light(1.0), 100), 1);
        assert_eq!(t.publish(light(2.0), 300), 2);
        let mut buf = [LightSample::zeroed(); 4];
        assert_eq!(t.drain_into(sub, 99, &mut buf).kept, 0);
        let d = t.drain_into(sub, 200, &mut buf);
        assert_eq!((d.kept, buf[0].seq, buf[0].value), (1, 1, 1.0));
        assert_eq!(t.take_events(sub, 200).samples_sent, 1);
        assert_eq!(t.next_event_ns(sub), Some(300));
    }

    #[test]
    fn a_full_buffer_discards_the_oldest_and_receive_latest_skips() {
        // wheel_cmd: buffer 2 (qos.rs).
        let mut t = MemTopic::<WheelCommand>::new();
        t.open_publisher();
        let sub = t.subscribe();
        for i in 0..5 {
            t.publish(WheelCommand::zeroed(), i);
        }
        assert_eq!(t.overflowed(sub), 3);
        let l = t.receive_latest(sub, 10).unwrap();
        assert_eq!((l.value.seq, l.skipped), (5, 1));
        assert!(t.receive_latest(sub, 10).is_none());
    }

    #[test]
    fn drain_keeps_the_newest_that_fit() {
        let mut t = MemTopic::<LightSample>::new();
        t.open_publisher();
        let sub = t.subscribe();
        for i in 0..6 {
            t.publish(light(i as f64), 0);
        }
        let mut buf = [LightSample::zeroed(); 4];
        let d = t.drain_into(sub, 0, &mut buf);
        assert_eq!((d.kept, d.dropped, buf[0].seq, buf[3].seq), (4, 2, 3, 6));
    }

    #[test]
    fn only_health_has_history() {
        let mut h = MemTopic::<Health>::new();
        h.open_publisher();
        h.publish(Health::zeroed(), 0);
        h.publish(Health::zeroed(), 1);
        let late = h.subscribe();
        assert_eq!(h.receive_latest(late, 5).map(|l| l.value.seq), Some(2));
        let mut c = MemTopic::<WheelCommand>::new();
        c.open_publisher();
        c.publish(WheelCommand::zeroed(), 0);
        let late = c.subscribe();
        assert!(c.receive_latest(late, 5).is_none());
    }

    #[test]
    fn a_held_topic_delivers_nothing_until_the_hold_ends_then_everything_at_once() {
        let mut t = MemTopic::<LightSample>::new();
        t.open_publisher();
        let sub = t.subscribe();
        t.publish(light(1.0), 100);
        t.publish(light(2.0), 300);
        t.hold_until(200, 1_000);
        t.publish(light(3.0), 400);
        let mut buf = [LightSample::zeroed(); 4];
        let d = t.drain_into(sub, 999, &mut buf);
        assert_eq!((d.kept, buf[0].seq), (1, 1), "visible before the hold: delivered");
        assert_eq!(t.take_events(sub, 999).samples_sent, 1);
        let d = t.drain_into(sub, 1_000, &mut buf);
        assert_eq!((d.kept, buf[0].seq, buf[1].seq), (2, 2, 3));
        assert_eq!(t.take_events(sub, 1_000).samples_sent, 2);
        t.publish(light(4.0), 1_100);
        assert_eq!(t.drain_into(sub, 1_100, &mut buf).kept, 1, "after the hold: as before");
    }

    #[test]
    fn a_clean_stop_is_reported_at_once_a_kill_only_after_a_scan() {
        let mut t = MemTopic::<LightSample>::new();
        t.open_publisher();
        let sub = t.subscribe();
        t.close_publisher(10);
        assert!(t.take_events(sub, 10).publisher_gone());
        t.open_publisher();
        assert_eq!(t.publish(light(0.0), 20), 1, "a new publisher numbers from 1");
        t.kill_publisher();
        assert!(!t.take_events(sub, 1_000).publisher_gone());
        assert_eq!(t.scan_dead(2_000), 1);
        assert_eq!(t.scan_dead(2_000), 0);
        assert_eq!(t.take_events(sub, 2_000).publisher_dead, 1);
    }
}
