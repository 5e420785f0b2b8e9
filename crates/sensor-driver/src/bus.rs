//! The bus side: one node, the `LightSample` publisher and the `Health` publisher.

use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::{
    BusOpenError, Health, Ipc, LightSample, ProcessKind, SendError, ServiceNames, TopicPublisher, create_node,
};

use crate::sink::Sink;

/// Name of the driver's iceoryx2 node (shows in `iox2 node list`).
pub const NODE_NAME: &str = "sensor-driver";

/// The driver's publishers. Fields drop in order: publishers before their node.
pub struct BusPorts {
    light: TopicPublisher<LightSample>,
    health: TopicPublisher<Health>,
    _node: Node<Ipc>,
}

impl BusPorts {
    /// Opens (or creates) `<prefix>/light` and `<prefix>/health/sensor_driver`. Signals
    /// are left to the process' own handler.
    pub fn open(names: &ServiceNames) -> Result<Self, BusOpenError> {
        let node = create_node(NODE_NAME, SignalHandlingMode::Disabled)?;
        let light = TopicPublisher::open(&node, names.light())?;
        let health = TopicPublisher::open(&node, names.health(ProcessKind::SensorDriver))?;
        Ok(Self { light, health, _node: node })
    }
}

impl Sink for BusPorts {
    type Error = SendError;

    /// Sends `sample` as given: its `t_publish_ns` was stamped by the driver.
    fn sample(&mut self, sample: LightSample) -> Result<(), SendError> {
        self.light.send(sample).map(|_| ())
    }

    fn health(&mut self, health: Health) -> Result<(), SendError> {
        self.health.send(health).map(|_| ())
    }
}
