//! Quality-of-service settings of every bus service, in one place.
//!
//! Every process opens each service with exactly these values (via [`crate::open`]), so
//! whichever process starts first creates it the same way and the others' "at least"
//! requirements are met. Rationale, shared by all topics:
//!
//! - **Safe overflow on, backpressure `DiscardData`**: a publisher never blocks (the daemon's
//!   tick and the drivers' read loops are real-time); a slow subscriber loses its *oldest*
//!   samples, never the newest.
//! - **One publisher per topic**: each topic has exactly one producing process; a second one
//!   is a misconfiguration (two daemons steering the same wheels) and must fail loudly. A
//!   crashed publisher's slot is freed by iceoryx2's dead-node cleanup when the restarted
//!   process opens the service. The two inputs *to* the daemon are the exception
//!   (`mode_request`, `manual_cmd`): several local tools may ask (the cli, the ROS 2 process,
//!   a test), and the daemon, their one subscriber that acts, arbitrates by source.
//! - **Eight subscribers**: the consumer plus status tool, recorder, benchmark and tests.
//! - **No history on control data**: a subscriber that (re)connects must never be handed an
//!   old light sample or wheel command; freshness is judged by the timestamps anyway. Only
//!   `Health` keeps the last record, so a status tool sees every process at once.
//! - **Event services** carry one notifier (the publisher side) and one listener per
//!   subscriber; no service-level deadline (each consumer sets its own deadline on its
//!   WaitSet, since the staleness limit is a per-process parameter).

use iceoryx2::prelude::BackpressureStrategy;

/// Settings of a publish-subscribe service and of the ports this crate opens on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PubSubQos {
    /// Maximum concurrent publishers.
    pub max_publishers: usize,
    /// Maximum concurrent subscribers.
    pub max_subscribers: usize,
    /// Maximum nodes that may open the service.
    pub max_nodes: usize,
    /// Samples a newly connected subscriber receives from the past.
    pub history_size: usize,
    /// Largest receive buffer a subscriber may request.
    pub subscriber_max_buffer_size: usize,
    /// Receive buffer of subscribers opened by this crate without an explicit size.
    pub subscriber_buffer_size: usize,
    /// Samples a subscriber may hold at once.
    pub subscriber_max_borrowed_samples: usize,
    /// Samples a publisher may loan at once.
    pub publisher_max_loaned_samples: usize,
    /// When a subscriber's buffer is full, replace its oldest sample instead of failing.
    pub safe_overflow: bool,
    /// What a publisher does if a buffer is full and overflow is off.
    pub backpressure: BackpressureStrategy,
}

/// Settings of an event service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventQos {
    /// Maximum concurrent notifiers.
    pub max_notifiers: usize,
    /// Maximum concurrent listeners.
    pub max_listeners: usize,
    /// Maximum nodes that may open the service.
    pub max_nodes: usize,
    /// Largest event id the service carries (see [`crate::events`]).
    pub event_id_max_value: usize,
}

/// QoS of one topic: its data service and its companion event service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicQos {
    /// The publish-subscribe service.
    pub data: PubSubQos,
    /// The event service (`<topic>/event`).
    pub event: EventQos,
}

/// Maximum nodes per service: every process and tool that touches the topic, with headroom.
pub const MAX_NODES: usize = 16;
/// Maximum subscribers (and listeners) per topic.
pub const MAX_SUBSCRIBERS: usize = 8;

const fn data(subscriber_max_buffer_size: usize, history_size: usize) -> PubSubQos {
    data_buffered(subscriber_max_buffer_size, subscriber_max_buffer_size, history_size)
}

/// A data QoS whose subscribers get `subscriber_buffer_size` unless they ask for more (up to
/// the maximum): the recorder opens every topic with the maximum.
const fn data_buffered(
    subscriber_max_buffer_size: usize,
    subscriber_buffer_size: usize,
    history_size: usize,
) -> PubSubQos {
    PubSubQos {
        max_publishers: 1,
        max_subscribers: MAX_SUBSCRIBERS,
        max_nodes: MAX_NODES,
        history_size,
        subscriber_max_buffer_size,
        subscriber_buffer_size,
        subscriber_max_borrowed_samples: 2,
        publisher_max_loaned_samples: 2,
        safe_overflow: true,
        backpressure: BackpressureStrategy::DiscardData,
    }
}

/// A data QoS for an input to the daemon that `max_publishers` processes may send on: no
/// history (a restarted daemon must not act on an old request or velocity).
const fn data_shared(max_publishers: usize, subscriber_max_buffer_size: usize) -> PubSubQos {
    let mut d = data(subscriber_max_buffer_size, 0);
    d.max_publishers = max_publishers;
    d
}

/// The event QoS of a topic with `max_notifiers` publishers.
const fn event_shared(max_notifiers: usize) -> EventQos {
    let mut e = EVENT;
    e.max_notifiers = max_notifiers;
    e
}

/// The event QoS shared by all single-publisher topics.
pub const EVENT: EventQos = EventQos {
    max_notifiers: 1,
    max_listeners: MAX_SUBSCRIBERS,
    max_nodes: MAX_NODES,
    event_id_max_value: crate::events::EVENT_ID_MAX,
};

/// `light`: buffer 32 so the daemon (and a recorder) can consume every sample even when the
/// sensor runs several times faster than the tick or a consumer stalls for a few ms; the
/// daemon runs the GEKF on each new sample, newest last.
pub const LIGHT: TopicQos = TopicQos { data: data(32, 0), event: EVENT };

/// `wheel_cmd`: buffer 2 by default, no history. The bridge only ever wants the newest
/// command; with safe overflow a stalled bridge finds at most one older command before the
/// newest, and a restarted bridge never receives a command from before it started. A
/// recorder opens it with the maximum, 64 (0.64 s at 100 Hz), so a busy machine does not
/// make it lose commands.
pub const WHEEL_CMD: TopicQos = TopicQos { data: data_buffered(64, 2, 0), event: EVENT };

/// `wheel_state`: buffer 8 by default; the daemon uses the newest, a recorder drains all
/// with the maximum buffer, 64.
pub const WHEEL_STATE: TopicQos = TopicQos { data: data_buffered(64, 8, 0), event: EVENT };

/// `telemetry`: buffer 64 so a recorder writing files can lag 64 ticks (64 ms at 1 kHz)
/// without losing records.
pub const TELEMETRY: TopicQos = TopicQos { data: data(64, 0), event: EVENT };

/// `ground_truth` (simulator only): buffer 64 like telemetry, so a recorder can lag
/// 0.64 s at 100 Hz without losing records; no history, like all data topics.
pub const GROUND_TRUTH: TopicQos = TopicQos { data: data(64, 0), event: EVENT };

/// `health/<process>`: history 1 so a status tool started late immediately gets each
/// process' last record; buffer 4 (records are slow, ~1 Hz plus state changes).
pub const HEALTH: TopicQos = TopicQos { data: data(4, 1), event: EVENT };

/// `mode` (the daemon's [`ModeState`](crate::ModeState)): history 1 like health, so a status
/// tool or the ROS 2 process that connects late has the mode at once; buffer 8 so a
/// requester waiting for its echo keeps the records of a burst of changes.
pub const MODE: TopicQos = TopicQos { data: data(8, 1), event: EVENT };

/// Publishers of `mode_request`: the cli invocations that overlap, the ROS 2 process, tests.
pub const MODE_REQUEST_PUBLISHERS: usize = 4;

/// `mode_request`: up to [`MODE_REQUEST_PUBLISHERS`] requesters, buffer 8 (the daemon takes
/// them all at its next tick), no history.
pub const MODE_REQUEST: TopicQos =
    TopicQos { data: data_shared(MODE_REQUEST_PUBLISHERS, 8), event: event_shared(MODE_REQUEST_PUBLISHERS) };

/// Publishers of `manual_cmd`: the ROS 2 process, a local teleop tool, tests.
pub const MANUAL_CMD_PUBLISHERS: usize = 4;

/// `manual_cmd`: up to [`MANUAL_CMD_PUBLISHERS`] teleop sources, buffer 16 (the daemon takes
/// them all each tick, the newest of the source holding manual wins), no history: a
/// restarted daemon never drives on a velocity from before it started.
pub const MANUAL_CMD: TopicQos =
    TopicQos { data: data_shared(MANUAL_CMD_PUBLISHERS, 16), event: event_shared(MANUAL_CMD_PUBLISHERS) };

/// `battery` (the motor bridge's reading of the OpenCR's, about 1 Hz): history 1 like health,
/// so the ROS 2 process or a status tool that connects late has the last reading at once.
pub const BATTERY: TopicQos = TopicQos { data: data(4, 1), event: EVENT };

/// `estimate` (the daemon's [`GradientEstimate`](crate::GradientEstimate), at its ticks):
/// buffer 16; the fleet link takes the newest, so it may lag without the daemon noticing; no
/// history.
pub const ESTIMATE: TopicQos = TopicQos { data: data(16, 0), event: EVENT };

/// `fleet_peer` (the fleet link's [`FleetPeer`](crate::FleetPeer) records, ~10 Hz per other
/// robot): buffer 64, so the daemon can take every record of a fleet of up to 64 robots
/// between two of its ticks (or a burst after a stall); no history: a restarted daemon starts
/// from fresh peers only.
pub const FLEET_PEER: TopicQos = TopicQos { data: data(64, 0), event: EVENT };

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [(&str, TopicQos); 11] = [
        ("light", LIGHT),
        ("wheel_cmd", WHEEL_CMD),
        ("wheel_state", WHEEL_STATE),
        ("telemetry", TELEMETRY),
        ("health", HEALTH),
        ("mode", MODE),
        ("mode_request", MODE_REQUEST),
        ("manual_cmd", MANUAL_CMD),
        ("battery", BATTERY),
        ("estimate", ESTIMATE),
        ("fleet_peer", FLEET_PEER),
    ];

    #[test]
    fn publishers_never_block_and_are_unique_except_the_daemons_inputs() {
        for (name, qos) in ALL {
            assert!(qos.data.safe_overflow, "{name}");
            assert_eq!(qos.data.backpressure, BackpressureStrategy::DiscardData, "{name}");
            let shared = matches!(name, "mode_request" | "manual_cmd");
            let publishers = if shared { 4 } else { 1 };
            assert_eq!(qos.data.max_publishers, publishers, "{name}");
            assert_eq!(qos.event.max_notifiers, publishers, "{name}");
        }
    }

    #[test]
    fn control_data_has_no_history_only_health_does() {
        assert_eq!(LIGHT.data.history_size, 0);
        assert_eq!(WHEEL_CMD.data.history_size, 0);
        assert_eq!(WHEEL_STATE.data.history_size, 0);
        assert_eq!(TELEMETRY.data.history_size, 0);
        assert_eq!(HEALTH.data.history_size, 1);
        assert_eq!(MODE.data.history_size, 1);
        assert_eq!(MODE_REQUEST.data.history_size, 0);
        assert_eq!(MANUAL_CMD.data.history_size, 0);
        assert_eq!(ESTIMATE.data.history_size, 0);
        assert_eq!(FLEET_PEER.data.history_size, 0);
    }

    #[test]
    fn buffers_are_consistent() {
        assert_eq!(WHEEL_CMD.data.subscriber_buffer_size, 2);
        assert_eq!(WHEEL_CMD.data.subscriber_max_buffer_size, 64);
        assert_eq!(LIGHT.data.subscriber_max_buffer_size, 32);
        for (name, qos) in ALL {
            let d = qos.data;
            assert!(d.subscriber_buffer_size >= 1, "{name}");
            assert!(d.subscriber_buffer_size <= d.subscriber_max_buffer_size, "{name}");
            assert!(d.history_size <= d.subscriber_max_buffer_size, "{name}");
            assert_eq!(qos.event.max_listeners, d.max_subscribers, "{name}");
            assert!(d.max_nodes >= d.max_publishers + d.max_subscribers, "{name}");
        }
    }
}
