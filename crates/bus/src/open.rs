//! Opening (or creating) each service and its ports with exactly the settings of [`crate::qos`].
//!
//! Every function uses `open_or_create`: processes start in any order, and whichever comes
//! first creates the service with the same QoS that the others then require.

use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::Node;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::events;
use crate::names::{Endpoint, ServiceNames};
use crate::node::Ipc;
use crate::payload::{EscTelemetry, Health, LightSample, ProcessKind, WheelCommand, WheelState};
use crate::topic::Topic;

/// Why a service or port could not be opened; always names the service. (Startup path, so
/// the name is an owned `String`; an iceoryx2 `ServiceName` would make every `Result` 270
/// bytes.)
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The publish-subscribe service could not be opened or created (often: it exists with a
    /// different payload type/size or weaker QoS, e.g. from an older build).
    #[error("cannot open or create publish-subscribe service '{service}' for {type_name}: {source}")]
    DataService {
        /// Service name.
        service: String,
        /// Payload type name.
        type_name: &'static str,
        /// iceoryx2 error.
        source: PublishSubscribeOpenOrCreateError,
    },
    /// The event service could not be opened or created.
    #[error("cannot open or create event service '{service}': {source}")]
    EventService {
        /// Service name.
        service: String,
        /// iceoryx2 error.
        source: EventOpenOrCreateError,
    },
    /// No publisher could be created (e.g. another process already publishes).
    #[error("cannot create publisher on '{service}': {source}")]
    Publisher {
        /// Service name.
        service: String,
        /// iceoryx2 error.
        source: PublisherCreateError,
    },
    /// No subscriber could be created (e.g. too many subscribers or buffer too large).
    #[error("cannot create subscriber on '{service}': {source}")]
    Subscriber {
        /// Service name.
        service: String,
        /// iceoryx2 error.
        source: SubscriberCreateError,
    },
    /// No notifier could be created.
    #[error("cannot create notifier on '{service}': {source}")]
    Notifier {
        /// Service name.
        service: String,
        /// iceoryx2 error.
        source: NotifierCreateError,
    },
    /// No listener could be created.
    #[error("cannot create listener on '{service}': {source}")]
    Listener {
        /// Service name.
        service: String,
        /// iceoryx2 error.
        source: ListenerCreateError,
    },
}

/// Why a process's bus side could not be set up: its node, or one of its services or ports.
#[derive(Debug, thiserror::Error)]
pub enum BusOpenError {
    /// Node creation failed.
    #[error(transparent)]
    Node(#[from] crate::node::NodeError),
    /// A service or port could not be opened.
    #[error(transparent)]
    Open(#[from] OpenError),
}

/// Opens or creates the topic's publish-subscribe service with its QoS.
pub fn open_data_service<T: Topic>(
    node: &Node<Ipc>,
    endpoint: &Endpoint<T>,
) -> Result<publish_subscribe::PortFactory<Ipc, T, ()>, OpenError> {
    let q = T::QOS.data;
    node.service_builder(endpoint.data_name())
        .publish_subscribe::<T>()
        .max_publishers(q.max_publishers)
        .max_subscribers(q.max_subscribers)
        .max_nodes(q.max_nodes)
        .history_size(q.history_size)
        .subscriber_max_buffer_size(q.subscriber_max_buffer_size)
        .subscriber_max_borrowed_samples(q.subscriber_max_borrowed_samples)
        .enable_safe_overflow(q.safe_overflow)
        .open_or_create()
        .map_err(|source| OpenError::DataService {
            service: endpoint.data_name().to_string(),
            type_name: T::TYPE_NAME,
            source,
        })
}

/// Opens or creates the topic's event service with its QoS and lifecycle events.
pub fn open_event_service<T: Topic>(
    node: &Node<Ipc>,
    endpoint: &Endpoint<T>,
) -> Result<event::PortFactory<Ipc>, OpenError> {
    let q = T::QOS.event;
    node.service_builder(endpoint.event_name())
        .event()
        .max_notifiers(q.max_notifiers)
        .max_listeners(q.max_listeners)
        .max_nodes(q.max_nodes)
        .event_id_max_value(q.event_id_max_value)
        .notifier_created_event(events::PUBLISHER_CONNECTED)
        .notifier_dropped_event(events::PUBLISHER_DISCONNECTED)
        .notifier_dead_event(events::PUBLISHER_DEAD)
        .disable_deadline()
        .open_or_create()
        .map_err(|source| OpenError::EventService { service: endpoint.event_name().to_string(), source })
}

/// A publisher on the topic. It stays valid after the service handle is dropped.
pub fn open_publisher<T: Topic>(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> Result<Publisher<Ipc, T, ()>, OpenError> {
    let q = T::QOS.data;
    open_data_service(node, endpoint)?
        .publisher_builder()
        .max_loaned_samples(q.publisher_max_loaned_samples)
        .backpressure_strategy(q.backpressure)
        .create()
        .map_err(|source| OpenError::Publisher { service: endpoint.data_name().to_string(), source })
}

/// A subscriber on the topic with the QoS' default buffer size.
pub fn open_subscriber<T: Topic>(
    node: &Node<Ipc>,
    endpoint: &Endpoint<T>,
) -> Result<Subscriber<Ipc, T, ()>, OpenError> {
    open_subscriber_with_buffer(node, endpoint, T::QOS.data.subscriber_buffer_size)
}

/// A subscriber with its own buffer size (1 ..= the QoS' `subscriber_max_buffer_size`),
/// e.g. 1 for a consumer that only ever wants the newest sample.
pub fn open_subscriber_with_buffer<T: Topic>(
    node: &Node<Ipc>,
    endpoint: &Endpoint<T>,
    buffer_size: usize,
) -> Result<Subscriber<Ipc, T, ()>, OpenError> {
    open_data_service(node, endpoint)?
        .subscriber_builder()
        .buffer_size(buffer_size)
        .create()
        .map_err(|source| OpenError::Subscriber { service: endpoint.data_name().to_string(), source })
}

/// A notifier on the topic's event service; `notify()` sends [`events::SAMPLE_SENT`].
pub fn open_notifier<T: Topic>(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> Result<Notifier<Ipc>, OpenError> {
    open_event_service(node, endpoint)?
        .notifier_builder()
        .default_event_id(events::SAMPLE_SENT)
        .create()
        .map_err(|source| OpenError::Notifier { service: endpoint.event_name().to_string(), source })
}

/// A listener on the topic's event service (attach it to a WaitSet, or wait on it).
pub fn open_listener<T: Topic>(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> Result<Listener<Ipc>, OpenError> {
    open_event_service(node, endpoint)?
        .listener_builder()
        .create()
        .map_err(|source| OpenError::Listener { service: endpoint.event_name().to_string(), source })
}

/// Per-topic shorthands over the generic openers.
macro_rules! topic_openers {
    ($endpoint:ident, $ty:ty, $publisher:ident, $subscriber:ident, $notifier:ident, $listener:ident) => {
        #[doc = concat!("Publisher on `<prefix>/", stringify!($endpoint), "`.")]
        pub fn $publisher(node: &Node<Ipc>, names: &ServiceNames) -> Result<Publisher<Ipc, $ty, ()>, OpenError> {
            open_publisher(node, names.$endpoint())
        }

        #[doc = concat!("Subscriber on `<prefix>/", stringify!($endpoint), "`.")]
        pub fn $subscriber(node: &Node<Ipc>, names: &ServiceNames) -> Result<Subscriber<Ipc, $ty, ()>, OpenError> {
            open_subscriber(node, names.$endpoint())
        }

        #[doc = concat!("Notifier on `<prefix>/", stringify!($endpoint), "/event`.")]
        pub fn $notifier(node: &Node<Ipc>, names: &ServiceNames) -> Result<Notifier<Ipc>, OpenError> {
            open_notifier(node, names.$endpoint())
        }

        #[doc = concat!("Listener on `<prefix>/", stringify!($endpoint), "/event`.")]
        pub fn $listener(node: &Node<Ipc>, names: &ServiceNames) -> Result<Listener<Ipc>, OpenError> {
            open_listener(node, names.$endpoint())
        }
    };
}

topic_openers!(
    light,
    LightSample,
    open_light_publisher,
    open_light_subscriber,
    open_light_notifier,
    open_light_listener
);
topic_openers!(
    wheel_cmd,
    WheelCommand,
    open_wheel_cmd_publisher,
    open_wheel_cmd_subscriber,
    open_wheel_cmd_notifier,
    open_wheel_cmd_listener
);
topic_openers!(
    wheel_state,
    WheelState,
    open_wheel_state_publisher,
    open_wheel_state_subscriber,
    open_wheel_state_notifier,
    open_wheel_state_listener
);
topic_openers!(
    telemetry,
    EscTelemetry,
    open_telemetry_publisher,
    open_telemetry_subscriber,
    open_telemetry_notifier,
    open_telemetry_listener
);

/// Publisher on `<prefix>/health/<process>`.
pub fn open_health_publisher(
    node: &Node<Ipc>,
    names: &ServiceNames,
    process: ProcessKind,
) -> Result<Publisher<Ipc, Health, ()>, OpenError> {
    open_publisher(node, names.health(process))
}

/// Subscriber on `<prefix>/health/<process>`.
pub fn open_health_subscriber(
    node: &Node<Ipc>,
    names: &ServiceNames,
    process: ProcessKind,
) -> Result<Subscriber<Ipc, Health, ()>, OpenError> {
    open_subscriber(node, names.health(process))
}

/// Notifier on `<prefix>/health/<process>/event`.
pub fn open_health_notifier(
    node: &Node<Ipc>,
    names: &ServiceNames,
    process: ProcessKind,
) -> Result<Notifier<Ipc>, OpenError> {
    open_notifier(node, names.health(process))
}

/// Listener on `<prefix>/health/<process>/event`.
pub fn open_health_listener(
    node: &Node<Ipc>,
    names: &ServiceNames,
    process: ProcessKind,
) -> Result<Listener<Ipc>, OpenError> {
    open_listener(node, names.health(process))
}
