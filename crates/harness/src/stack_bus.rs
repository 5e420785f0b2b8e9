//! Every topic of one robot's bus (docs/bus.md) as in-memory topics: what the processes of
//! one stack share. Shared by the hosts of a run through `Rc<RefCell<..>>`, borrowed only
//! inside one port call, so a loop that calls into another (a bridge transaction that lets
//! the world answer) never finds it borrowed.

use std::cell::RefCell;
use std::rc::Rc;

use lightseek_bus::payload::GroundTruth;
use lightseek_bus::{
    EscTelemetry, FleetPeer, GradientEstimate, Health, LightSample, ManualCommand, ModeRequest, ModeState, ProcessKind,
    WheelCommand, WheelState,
};

use crate::mem_bus::MemTopic;

/// One robot's topics.
#[derive(Debug, Default)]
pub struct StackBus {
    /// `light`: sensor-driver to lightseekd.
    pub light: MemTopic<LightSample>,
    /// `wheel_cmd`: lightseekd to motor-bridge.
    pub wheel_cmd: MemTopic<WheelCommand>,
    /// `wheel_state`: motor-bridge to lightseekd.
    pub wheel_state: MemTopic<WheelState>,
    /// `telemetry`: lightseekd to recorders.
    pub telemetry: MemTopic<EscTelemetry>,
    /// `ground_truth`: the world to recorders and judges.
    pub ground_truth: MemTopic<GroundTruth>,
    /// `health/<process>`, in [`ProcessKind::ALL`] order.
    pub health: [MemTopic<Health>; 4],
    /// `mode`: lightseekd's operating mode to the tools.
    pub mode: MemTopic<ModeState>,
    /// `mode_request`: a test (standing for `lightseek seek`, the ROS 2 process) to lightseekd.
    pub mode_request: MemTopic<ModeRequest>,
    /// `manual_cmd`: a test's teleop source to lightseekd.
    pub manual_cmd: MemTopic<ManualCommand>,
    /// `estimate`: lightseekd's gradient estimate to the fleet link.
    pub estimate: MemTopic<GradientEstimate>,
    /// `fleet_peer`: the fleet link's reports of the other robots to lightseekd.
    pub fleet_peer: MemTopic<FleetPeer>,
    /// Processes killed and not yet found by a dead-node scan.
    dead_nodes: u64,
}

/// A stack's bus, shared by its hosts.
pub type SharedBus = Rc<RefCell<StackBus>>;

impl StackBus {
    /// A bus with no publisher and no subscriber yet.
    pub fn shared() -> SharedBus {
        Rc::new(RefCell::new(StackBus::default()))
    }

    /// The health topic of `kind`.
    pub fn health_of(&mut self, kind: ProcessKind) -> &mut MemTopic<Health> {
        let i = ProcessKind::ALL.iter().position(|k| *k == kind).unwrap_or(0);
        &mut self.health[i]
    }

    /// The process `kind` was killed: its publishers are dead, and stay unreported until a
    /// dead-node scan finds its node.
    pub fn kill(&mut self, kind: ProcessKind) {
        match kind {
            ProcessKind::SensorDriver => self.light.kill_publisher(),
            ProcessKind::Daemon => {
                self.wheel_cmd.kill_publisher();
                self.telemetry.kill_publisher();
                self.mode.kill_publisher();
                self.estimate.kill_publisher();
            }
            ProcessKind::MotorBridge => self.wheel_state.kill_publisher(),
            ProcessKind::Sim => self.ground_truth.kill_publisher(),
        }
        self.health_of(kind).kill_publisher();
        self.dead_nodes += 1;
    }

    /// A dead-node scan at `visible_ns` (iceoryx2 cleans up every dead node it finds, whoever
    /// asks): each dead publisher's PUBLISHER_DEAD goes out; how many dead nodes it found.
    pub fn scan_dead(&mut self, visible_ns: u64) -> u64 {
        self.light.scan_dead(visible_ns);
        self.wheel_cmd.scan_dead(visible_ns);
        self.wheel_state.scan_dead(visible_ns);
        self.telemetry.scan_dead(visible_ns);
        self.ground_truth.scan_dead(visible_ns);
        self.mode.scan_dead(visible_ns);
        self.estimate.scan_dead(visible_ns);
        self.fleet_peer.scan_dead(visible_ns);
        for h in &mut self.health {
            h.scan_dead(visible_ns);
        }
        std::mem::take(&mut self.dead_nodes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_killed_daemon_is_one_dead_node_whose_command_publisher_dies_at_the_scan() {
        let mut bus = StackBus::default();
        bus.wheel_cmd.open_publisher();
        bus.telemetry.open_publisher();
        bus.health_of(ProcessKind::Daemon).open_publisher();
        let sub = bus.wheel_cmd.subscribe();
        bus.kill(ProcessKind::Daemon);
        assert!(!bus.wheel_cmd.take_events(sub, 100).publisher_gone());
        assert_eq!(bus.scan_dead(200), 1);
        assert_eq!(bus.scan_dead(300), 0);
        assert_eq!(bus.wheel_cmd.take_events(sub, 200).publisher_dead, 1);
    }
}
