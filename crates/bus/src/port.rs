//! Topic-level ports: a publisher paired with its notifier, a subscriber paired with its
//! listener. This is what the processes use; the raw iceoryx2 ports stay reachable.

use core::cell::Cell;
use core::time::Duration;
use std::os::fd::BorrowedFd;
use std::sync::Arc;

use iceoryx2::port::ReceiveError as IoxReceiveError;
use iceoryx2::port::SendError as IoxSendError;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::{Notifier, NotifierNotifyError};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{FileDescriptor, FileDescriptorBased, Node, SynchronousMultiplexing};
use rustix::event::{PollFd, PollFlags, poll};
use rustix::io::Errno;
use rustix::time::Timespec;

use crate::events::EventSummary;
use crate::names::Endpoint;
use crate::node::Ipc;
use crate::open::{self, OpenError};
use crate::topic::Topic;

/// Why a sample could not be published. Small on purpose (the service name is a shared
/// `Arc<str>`, cloned without allocating), since `send` runs in the control tick.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    /// The sample was not delivered.
    #[error("cannot publish on '{service}': {source}")]
    Publish {
        /// Data service name.
        service: Arc<str>,
        /// iceoryx2 error.
        source: IoxSendError,
    },
    /// The sample was delivered but listeners were not woken.
    #[error("published on '{service}' but cannot notify its listeners: {source}")]
    Notify {
        /// Event service name.
        service: Arc<str>,
        /// iceoryx2 error.
        source: NotifierNotifyError,
    },
}

/// Why receiving failed.
#[derive(Debug, thiserror::Error)]
pub enum ReceiveError {
    /// Taking a sample failed.
    #[error("cannot receive from '{service}': {source}")]
    Receive {
        /// Data service name.
        service: Arc<str>,
        /// iceoryx2 error.
        source: IoxReceiveError,
    },
    /// Waiting for or draining events failed.
    #[error("cannot wait for events on '{service}': {source}")]
    Wait {
        /// Event service name.
        service: Arc<str>,
        /// iceoryx2 error.
        source: ListenerWaitError,
    },
    /// Waiting on the listener's descriptor failed.
    #[error("cannot wait for events on '{service}': ppoll failed with errno {errno}")]
    Poll {
        /// Event service name.
        service: Arc<str>,
        /// The OS error number.
        errno: i32,
    },
}

/// Publishes a topic: numbers each sample (`seq` = 1, 2, ...) and wakes listeners.
#[derive(Debug)]
pub struct TopicPublisher<T: Topic> {
    // Declared first so it drops first: PUBLISHER_DISCONNECTED goes out before the
    // publisher's ports close. Connected subscribers can still read what was sent.
    notifier: Notifier<Ipc>,
    publisher: Publisher<Ipc, T, ()>,
    data_service: Arc<str>,
    event_service: Arc<str>,
    last_seq: Cell<u64>,
}

impl<T: Topic> TopicPublisher<T> {
    /// Opens the data and event services and creates the publisher, then the notifier (so
    /// PUBLISHER_CONNECTED is only seen once the publisher exists).
    pub fn open(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> Result<Self, OpenError> {
        let publisher = open::open_publisher(node, endpoint)?;
        let notifier = open::open_notifier(node, endpoint)?;
        Ok(Self {
            notifier,
            publisher,
            data_service: endpoint.data_name().as_str().into(),
            event_service: endpoint.event_name().as_str().into(),
            last_seq: Cell::new(0),
        })
    }

    /// Publishes `value` with the next `seq` (overwriting the caller's) and notifies
    /// listeners with SAMPLE_SENT. Returns the `seq` used. Timestamps are the caller's job:
    /// each payload defines what its timestamp means.
    pub fn send(&self, mut value: T) -> Result<u64, SendError> {
        let seq = self.last_seq.get().wrapping_add(1);
        value.set_seq(seq);
        self.publisher
            .send_copy(value)
            .map_err(|source| SendError::Publish { service: Arc::clone(&self.data_service), source })?;
        self.last_seq.set(seq);
        self.notifier
            .notify()
            .map_err(|source| SendError::Notify { service: Arc::clone(&self.event_service), source })?;
        Ok(seq)
    }

    /// `seq` of the last sample published; 0 before the first.
    pub fn last_seq(&self) -> u64 {
        self.last_seq.get()
    }

    /// The raw iceoryx2 publisher (e.g. for zero-copy `loan_uninit`).
    pub fn publisher(&self) -> &Publisher<Ipc, T, ()> {
        &self.publisher
    }

    /// The raw iceoryx2 notifier.
    pub fn notifier(&self) -> &Notifier<Ipc> {
        &self.notifier
    }
}

/// The newest sample of a drain, and how many older ones were passed over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latest<T> {
    /// The newest sample.
    pub value: T,
    /// Older samples taken from the buffer and discarded in the same drain.
    pub skipped: usize,
}

/// What [`TopicSubscriber::drain_into`] took.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Drained {
    /// Samples now at the front of the buffer, oldest first.
    pub kept: usize,
    /// Older samples that did not fit.
    pub dropped: usize,
}

/// Subscribes to a topic and to its events. Attach it to a WaitSet (it is
/// [`SynchronousMultiplexing`] through its listener); on wake-up, call
/// [`take_events`](Self::take_events) to clear the wake-up, then receive.
#[derive(Debug)]
pub struct TopicSubscriber<T: Topic> {
    subscriber: Subscriber<Ipc, T, ()>,
    listener: Listener<Ipc>,
    data_service: Arc<str>,
    event_service: Arc<str>,
}

impl<T: Topic> TopicSubscriber<T> {
    /// Opens with the QoS' default buffer size.
    pub fn open(node: &Node<Ipc>, endpoint: &Endpoint<T>) -> Result<Self, OpenError> {
        Self::open_with_buffer(node, endpoint, T::QOS.data.subscriber_buffer_size)
    }

    /// Opens with `buffer_size` samples of receive buffer (1 ..= QoS maximum).
    pub fn open_with_buffer(node: &Node<Ipc>, endpoint: &Endpoint<T>, buffer_size: usize) -> Result<Self, OpenError> {
        // Listener first, so the publisher's PUBLISHER_CONNECTED and first SAMPLE_SENT are
        // not missed by a subscriber that is about to exist.
        let listener = open::open_listener(node, endpoint)?;
        let subscriber = open::open_subscriber_with_buffer(node, endpoint, buffer_size)?;
        Ok(Self {
            subscriber,
            listener,
            data_service: endpoint.data_name().as_str().into(),
            event_service: endpoint.event_name().as_str().into(),
        })
    }

    /// Takes the oldest buffered sample, if any (copied out of shared memory).
    pub fn receive(&self) -> Result<Option<T>, ReceiveError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(*sample.payload())),
            Ok(None) => Ok(None),
            Err(source) => Err(ReceiveError::Receive { service: Arc::clone(&self.data_service), source }),
        }
    }

    /// Drains the buffer into `buf`, oldest first, for consumers that must see every sample
    /// (the daemon's light input): returns how many were kept and how many older ones did not
    /// fit (`buf` keeps the newest). No allocation.
    pub fn drain_into(&self, buf: &mut [T]) -> Result<Drained, ReceiveError> {
        let mut total = 0_usize;
        while let Some(value) = self.receive()? {
            if let Some(slot) = buf.get_mut(total % buf.len().max(1)) {
                *slot = value;
            }
            total += 1;
        }
        let kept = total.min(buf.len());
        if total > buf.len() && !buf.is_empty() {
            // The ring wrapped: rotate so the oldest kept sample comes first.
            buf.rotate_left(total % buf.len());
        }
        Ok(Drained { kept, dropped: total - kept })
    }

    /// Drains the buffer and returns only the newest sample, for consumers that act on the
    /// freshest value (the motor bridge, the daemon's odometry input).
    pub fn receive_latest(&self) -> Result<Option<Latest<T>>, ReceiveError> {
        let mut latest: Option<Latest<T>> = None;
        while let Some(value) = self.receive()? {
            let skipped = latest.map_or(0, |l| l.skipped + 1);
            latest = Some(Latest { value, skipped });
        }
        Ok(latest)
    }

    /// Drains pending events without blocking (clears the WaitSet wake-up).
    pub fn take_events(&self) -> Result<EventSummary, ReceiveError> {
        let mut summary = EventSummary::default();
        self.listener
            .try_wait(|a| summary.record(a))
            .map_err(|source| ReceiveError::Wait { service: Arc::clone(&self.event_service), source })?;
        Ok(summary)
    }

    /// Blocks until an event arrives or `timeout` passes, then drains all pending events.
    /// An empty summary means the timeout passed, or a signal (e.g. SIGTERM) ended the wait
    /// early: the caller's own stop flag decides what a signal means.
    ///
    /// The wait is `ppoll` on the listener's socket, not iceoryx2's timed wait: that one is a
    /// socket receive timeout, which Linux keeps in scheduler ticks (1-10 ms), so it returned
    /// milliseconds late (docs/benchmarks.md). `ppoll` sleeps on a high-resolution timer.
    pub fn wait_events(&self, timeout: Duration) -> Result<EventSummary, ReceiveError> {
        let summary = self.take_events()?;
        if !summary.is_empty() {
            return Ok(summary);
        }
        // SAFETY: `native_handle` only reads the listener's descriptor number; the listener
        // owns that descriptor and keeps it open as long as `self`, which outlives this borrow
        // (it ends with this call).
        let fd = unsafe { BorrowedFd::borrow_raw(self.listener.file_descriptor().native_handle()) };
        let timeout = Timespec::try_from(timeout).unwrap_or(Timespec { tv_sec: i64::MAX, tv_nsec: 0 });
        let mut fds = [PollFd::new(&fd, PollFlags::IN)];
        match poll(&mut fds, Some(&timeout)) {
            Ok(_) | Err(Errno::INTR) => {}
            Err(e) => {
                return Err(ReceiveError::Poll { service: Arc::clone(&self.event_service), errno: e.raw_os_error() });
            }
        }
        self.take_events()
    }

    /// The raw iceoryx2 subscriber (e.g. to borrow samples without copying).
    pub fn subscriber(&self) -> &Subscriber<Ipc, T, ()> {
        &self.subscriber
    }

    /// The raw iceoryx2 listener.
    pub fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }
}

impl<T: Topic> FileDescriptorBased for TopicSubscriber<T> {
    fn file_descriptor(&self) -> &FileDescriptor {
        self.listener.file_descriptor()
    }
}

impl<T: Topic> SynchronousMultiplexing for TopicSubscriber<T> {}
