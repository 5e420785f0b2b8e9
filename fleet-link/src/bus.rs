//! The link's iceoryx2 side: it reads the daemon's `estimate` and `mode`, and writes only
//! `fleet_peer`. It holds no port on `wheel_cmd`, `mode_request` or `manual_cmd`: nothing from
//! the network can reach a motor through it (docs/fleet.md, "Security").

use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::payload::ModeState;
use lightseek_bus::{
    BusOpenError, FleetPeer, GradientEstimate, Ipc, ReceiveError, SendError, ServiceNames, TopicPublisher,
    TopicSubscriber, create_node,
};

/// Name of the link's iceoryx2 node.
pub const NODE_NAME: &str = "fleet-link";

/// The link's bus ports. Fields drop in order: ports before their node.
pub struct BusPorts {
    estimate: TopicSubscriber<GradientEstimate>,
    mode: TopicSubscriber<ModeState>,
    peers: TopicPublisher<FleetPeer>,
    _node: Node<Ipc>,
}

impl BusPorts {
    /// Opens the two subscriptions and the one publisher.
    pub fn open(names: &ServiceNames) -> Result<Self, BusOpenError> {
        let node = create_node(NODE_NAME, SignalHandlingMode::Disabled)?;
        let estimate = TopicSubscriber::open(&node, names.estimate())?;
        let mode = TopicSubscriber::open(&node, names.mode())?;
        let peers = TopicPublisher::open(&node, names.fleet_peer())?;
        Ok(Self { estimate, mode, peers, _node: node })
    }

    /// The next estimate record, oldest first.
    pub fn estimate(&self) -> Result<Option<GradientEstimate>, ReceiveError> {
        self.estimate.receive()
    }

    /// The next mode record, oldest first.
    pub fn mode(&self) -> Result<Option<ModeState>, ReceiveError> {
        self.mode.receive()
    }

    /// Publishes one accepted peer.
    pub fn publish_peer(&self, peer: FleetPeer) -> Result<u64, SendError> {
        self.peers.send(peer)
    }
}
