//! The bridge's iceoryx2 side: it reads what the stack publishes and writes only the
//! daemon's two inputs that several tools share (`manual_cmd`, `mode_request`). It is never
//! a publisher of `wheel_cmd`: every manual command goes through the daemon's limits and
//! deadman.

use std::os::fd::BorrowedFd;

use lightseek_bus::iceoryx2::prelude::{FileDescriptorBased, Node, SignalHandlingMode};
use lightseek_bus::payload::{CommandSource, ManualCommand, ModeAction, ModeRequest, ModeState};
use lightseek_bus::{
    Battery, BusOpenError, EscTelemetry, EventSummary, Ipc, LightSample, ReceiveError, SendError, ServiceNames,
    TopicPublisher, TopicSubscriber, WheelState, create_node,
};

/// Name of the bridge's iceoryx2 node.
pub const NODE_NAME: &str = "ros2-bridge";

/// Wheel states the bridge's subscription buffers: the QoS maximum, 0.64 s at 100 Hz, since
/// the loop drains the bus every [`crate::run::MAX_BATCH_NS`] (a default buffer of 8 would
/// leave 30 ms of slack at nice 10 on a loaded machine).
pub const WHEEL_STATE_BUFFER: usize = 64;

/// The bridge's bus ports. Fields drop in order: ports before their node.
pub struct BusPorts {
    wheel_state: TopicSubscriber<WheelState>,
    light: TopicSubscriber<LightSample>,
    telemetry: TopicSubscriber<EscTelemetry>,
    mode: TopicSubscriber<ModeState>,
    battery: TopicSubscriber<Battery>,
    manual: Option<TopicPublisher<ManualCommand>>,
    requests: Option<TopicPublisher<ModeRequest>>,
    _node: Node<Ipc>,
}

impl BusPorts {
    /// Opens the subscriptions, and the `manual_cmd` / `mode_request` publishers only when
    /// teleop / the services are on (a bridge that may not move the robot holds no port that
    /// could).
    pub fn open(names: &ServiceNames, manual: bool, requests: bool) -> Result<Self, BusOpenError> {
        let node = create_node(NODE_NAME, SignalHandlingMode::Disabled)?;
        let wheel_state = TopicSubscriber::open_with_buffer(&node, names.wheel_state(), WHEEL_STATE_BUFFER)?;
        let light = TopicSubscriber::open(&node, names.light())?;
        let telemetry = TopicSubscriber::open(&node, names.telemetry())?;
        let mode = TopicSubscriber::open(&node, names.mode())?;
        let battery = TopicSubscriber::open(&node, names.battery())?;
        let manual = if manual { Some(TopicPublisher::open(&node, names.manual_cmd())?) } else { None };
        let requests = if requests { Some(TopicPublisher::open(&node, names.mode_request())?) } else { None };
        Ok(Self { wheel_state, light, telemetry, mode, battery, manual, requests, _node: node })
    }

    /// The next wheel state, oldest first.
    pub fn wheel_state(&self) -> Result<Option<WheelState>, ReceiveError> {
        self.wheel_state.receive()
    }

    /// The next light sample, oldest first.
    pub fn light(&self) -> Result<Option<LightSample>, ReceiveError> {
        self.light.receive()
    }

    /// The next telemetry record, oldest first.
    pub fn telemetry(&self) -> Result<Option<EscTelemetry>, ReceiveError> {
        self.telemetry.receive()
    }

    /// The next mode record, oldest first.
    pub fn mode(&self) -> Result<Option<ModeState>, ReceiveError> {
        self.mode.receive()
    }

    /// The descriptor of the mode topic's listener, for the loop's poll to wake on the
    /// daemon's mode records while a service call waits for one (it stays owned here).
    pub fn mode_fd(&self) -> BorrowedFd<'_> {
        // SAFETY: `native_handle` only reads the listener's descriptor number; the listener
        // owns that descriptor and keeps it open as long as `self`, which the returned borrow
        // cannot outlive.
        unsafe { BorrowedFd::borrow_raw(self.mode.listener().file_descriptor().native_handle()) }
    }

    /// Clears the mode topic's pending events, so its next record wakes the poll again.
    pub fn take_mode_events(&self) -> Result<EventSummary, ReceiveError> {
        self.mode.take_events()
    }

    /// The next battery reading, oldest first.
    pub fn battery(&self) -> Result<Option<Battery>, ReceiveError> {
        self.battery.receive()
    }

    /// Sends a manual velocity (already through the gate) stamped `now_ns`.
    pub fn manual(&self, linear_mps: f64, angular_radps: f64, now_ns: u64) -> Result<(), SendError> {
        match &self.manual {
            Some(p) => p.send(ManualCommand::new(CommandSource::Ros2, linear_mps, angular_radps, now_ns)).map(|_| ()),
            None => Ok(()),
        }
    }

    /// Sends a mode request.
    pub fn request(&self, action: ModeAction, request_id: u64, now_ns: u64) -> Result<(), SendError> {
        match &self.requests {
            Some(p) => p.send(ModeRequest::new(action, CommandSource::Ros2, request_id, now_ns)).map(|_| ()),
            None => Ok(()),
        }
    }
}
