//! The motor bridge's loop ([`lightseek_motor_bridge::BridgeNode`]) on the in-memory bus, its device on
//! the motor line's host end ([`MotorTransport`]), whose transactions let the world's emulated
//! device answer within the same poll.

use std::io;

use lightseek_bus::{EventSummary, Health, ProcessKind, WheelCommand, WheelState};
use lightseek_motor_bridge::config::Settings;
use lightseek_motor_bridge::{BridgeNode, BridgePorts, Step};
use lightseek_runtime::{Exit, Wake};

use crate::clock::SimClock;
use crate::latency::LatencyModel;
use crate::mem_bus::MemSubscriber;
use crate::serial::{DeviceRunner, HostEnd, MotorTransport};
use crate::stack_bus::SharedBus;

/// What became of the bridge after a poll.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BridgeState {
    /// Running; poll again as this says.
    Running(Wake),
    /// Exited with this code (device never came up, or stopped).
    Exited(Exit),
}

/// The motor-bridge process.
pub struct BridgeHost {
    node: BridgeNode<MotorTransport>,
    commands: MemSubscriber<WheelCommand>,
    end: HostEnd,
    runner: DeviceRunner,
    latency: LatencyModel,
    wake: Wake,
    stop_requested: bool,
}

impl std::fmt::Debug for BridgeHost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BridgeHost").field("wake", &self.wake).finish_non_exhaustive()
    }
}

impl BridgeHost {
    /// Starts the process at the clock's time; its device is on `end`, served by `runner`.
    pub fn start(
        settings: &Settings,
        end: HostEnd,
        runner: DeviceRunner,
        bus: &SharedBus,
        clock: &SimClock,
        latency: LatencyModel,
    ) -> Self {
        let now = clock.now_ns();
        let mut b = bus.borrow_mut();
        let commands = b.wheel_cmd.subscribe();
        b.wheel_state.open_publisher();
        b.health_of(ProcessKind::MotorBridge).open_publisher();
        BridgeHost {
            node: BridgeNode::new(settings, now),
            commands,
            end,
            runner,
            latency,
            wake: Wake::at(now),
            stop_requested: false,
        }
    }

    /// One poll at the clock's time.
    pub fn poll(&mut self, bus: &SharedBus, clock: &SimClock) -> BridgeState {
        let now = clock.now_ns();
        let (node, mut ports) = self.split(bus, clock);
        match node.poll(now, &mut ports) {
            Step::Wake(w) => {
                self.wake = w;
                BridgeState::Running(w)
            }
            Step::Failed(exit) => BridgeState::Exited(exit),
            Step::Stop(exit) => {
                node.stop(&mut ports);
                BridgeState::Exited(exit)
            }
        }
    }

    /// A clean stop (SIGTERM): zero and torque off, the final state, then the publishers leave.
    pub fn stop(&mut self, bus: &SharedBus, clock: &SimClock) {
        self.stop_requested = true;
        if let BridgeState::Running(_) = self.poll(bus, clock) {
            let (node, mut ports) = self.split(bus, clock);
            node.stop(&mut ports);
        }
        let t = clock.now_ns();
        let mut b = bus.borrow_mut();
        b.wheel_state.close_publisher(t);
        b.health_of(ProcessKind::MotorBridge).close_publisher(t);
        b.wheel_cmd.unsubscribe(self.commands);
    }

    /// SIGKILL: the port closes, the publishers die unannounced.
    pub fn kill(&mut self, bus: &SharedBus) {
        self.end.close();
        let mut b = bus.borrow_mut();
        b.kill(ProcessKind::MotorBridge);
        b.wheel_cmd.unsubscribe(self.commands);
    }

    /// When input ends the current wait early: the command topic's next event (or, while
    /// spinning, its next sample).
    pub fn input_ns(&self, bus: &SharedBus) -> Option<u64> {
        if !self.wake.on_input {
            return None;
        }
        bus.borrow().wheel_cmd.next_event_ns(self.commands)
    }

    /// The loop and its ports, borrowed apart.
    fn split<'a>(
        &'a mut self,
        bus: &'a SharedBus,
        clock: &'a SimClock,
    ) -> (&'a mut BridgeNode<MotorTransport>, Ports<'a>) {
        let ports = Ports {
            bus,
            clock,
            latency: &mut self.latency,
            commands: self.commands,
            end: &self.end,
            runner: &self.runner,
            stop_requested: self.stop_requested,
        };
        (&mut self.node, ports)
    }

    /// The loop.
    pub fn node(&self) -> &BridgeNode<MotorTransport> {
        &self.node
    }
}

struct Ports<'a> {
    bus: &'a SharedBus,
    clock: &'a SimClock,
    latency: &'a mut LatencyModel,
    commands: MemSubscriber<WheelCommand>,
    end: &'a HostEnd,
    runner: &'a DeviceRunner,
    stop_requested: bool,
}

impl Ports<'_> {
    fn visible(&mut self) -> u64 {
        super::delivered_ns(self.clock, self.latency)
    }
}

impl BridgePorts for Ports<'_> {
    type Transport = MotorTransport;
    type Error = io::Error;

    fn stop_requested(&mut self) -> bool {
        self.stop_requested
    }

    fn take_command_events(&mut self) -> Result<EventSummary, io::Error> {
        Ok(self.bus.borrow_mut().wheel_cmd.take_events(self.commands, self.clock.now_ns()))
    }

    fn receive_latest_command(&mut self) -> Result<Option<WheelCommand>, io::Error> {
        Ok(self.bus.borrow_mut().wheel_cmd.receive_latest(self.commands, self.clock.now_ns()).map(|l| l.value))
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        let t = self.visible();
        self.bus.borrow_mut().scan_dead(t)
    }

    fn send_state(&mut self, state: WheelState) -> Result<(), io::Error> {
        let t = self.visible();
        self.bus.borrow_mut().wheel_state.publish(state, t);
        Ok(())
    }

    fn send_health(&mut self, health: Health) -> Result<(), io::Error> {
        let t = self.visible();
        self.bus.borrow_mut().health_of(ProcessKind::MotorBridge).publish(health, t);
        Ok(())
    }

    fn open_transport(&mut self) -> Result<MotorTransport, io::Error> {
        let mut end = self.end.clone();
        end.open()?;
        Ok(MotorTransport::new(end, self.runner.clone()))
    }

    fn now_ns(&mut self) -> u64 {
        self.clock.now_ns()
    }

    fn ready(&mut self) {}

    fn keep_alive(&mut self) {}
}
