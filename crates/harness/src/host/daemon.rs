//! lightseekd's loop ([`lightseek_daemon::DaemonNode`]) on the in-memory bus: the ports it reads and
//! writes, stamps from the virtual clock plus a tick cost drawn from the latency model.

use std::convert::Infallible;

use lightseek_bus::{
    Drained, EscTelemetry, EventSummary, FleetPeer, GradientEstimate, Health, LightSample, ManualCommand, ModeRequest,
    ModeState, ProcessKind, WheelCommand, WheelState,
};
use lightseek_daemon::{DaemonNode, DaemonPorts, ValidDaemonConfig};
use lightseek_runtime::Wake;

use crate::clock::SimClock;
use crate::latency::{Hop, LatencyModel};
use crate::mem_bus::MemSubscriber;
use crate::stack_bus::SharedBus;

/// The daemon process: its loop and its bus ports.
#[derive(Debug)]
pub struct DaemonHost {
    node: DaemonNode,
    light: MemSubscriber<LightSample>,
    wheels: MemSubscriber<WheelState>,
    inputs: ModeInputs,
    latency: LatencyModel,
    wake: Wake,
}

/// The daemon's subscriptions to its mode inputs.
#[derive(Debug, Clone, Copy)]
struct ModeInputs {
    requests: MemSubscriber<ModeRequest>,
    manual: MemSubscriber<ManualCommand>,
    peers: MemSubscriber<FleetPeer>,
}

impl DaemonHost {
    /// Starts the process at the clock's time: opens its publishers and subscribers.
    pub fn start(cfg: &ValidDaemonConfig, bus: &SharedBus, clock: &SimClock, latency: LatencyModel) -> Self {
        let now = clock.now_ns();
        let mut b = bus.borrow_mut();
        let light = b.light.subscribe();
        let wheels = b.wheel_state.subscribe();
        let inputs = ModeInputs {
            requests: b.mode_request.subscribe(),
            manual: b.manual_cmd.subscribe(),
            peers: b.fleet_peer.subscribe(),
        };
        b.estimate.open_publisher();
        b.wheel_cmd.open_publisher();
        b.telemetry.open_publisher();
        b.mode.open_publisher();
        b.health_of(ProcessKind::Daemon).open_publisher();
        DaemonHost { node: DaemonNode::new(cfg, now), light, wheels, inputs, latency, wake: Wake::at(now) }
    }

    /// One poll at the clock's time; returns (and remembers) the wake it asks for.
    pub fn poll(&mut self, bus: &SharedBus, clock: &SimClock) -> Wake {
        let now = clock.now_ns();
        let mut ports = Ports {
            bus,
            clock,
            latency: &mut self.latency,
            light: self.light,
            wheels: self.wheels,
            inputs: self.inputs,
            stamp: None,
        };
        self.wake = self.node.poll(now, &mut ports);
        self.wake
    }

    /// A clean stop (SIGTERM): the stop command and health, then the publishers leave.
    pub fn stop(&mut self, bus: &SharedBus, clock: &SimClock) {
        let now = clock.now_ns();
        let mut ports = Ports {
            bus,
            clock,
            latency: &mut self.latency,
            light: self.light,
            wheels: self.wheels,
            inputs: self.inputs,
            stamp: None,
        };
        self.node.stop(now, &mut ports);
        let t = clock.now_ns();
        let mut b = bus.borrow_mut();
        b.wheel_cmd.close_publisher(t);
        b.telemetry.close_publisher(t);
        b.mode.close_publisher(t);
        b.estimate.close_publisher(t);
        b.health_of(ProcessKind::Daemon).close_publisher(t);
        b.fleet_peer.unsubscribe(self.inputs.peers);
        b.light.unsubscribe(self.light);
        b.wheel_state.unsubscribe(self.wheels);
        b.mode_request.unsubscribe(self.inputs.requests);
        b.manual_cmd.unsubscribe(self.inputs.manual);
    }

    /// SIGKILL: the publishers die unannounced.
    pub fn kill(&mut self, bus: &SharedBus) {
        let mut b = bus.borrow_mut();
        b.kill(ProcessKind::Daemon);
        b.fleet_peer.unsubscribe(self.inputs.peers);
        b.light.unsubscribe(self.light);
        b.wheel_state.unsubscribe(self.wheels);
        b.mode_request.unsubscribe(self.inputs.requests);
        b.manual_cmd.unsubscribe(self.inputs.manual);
    }

    /// When input ends the current wait early: the light topic's next event while the tick
    /// waits for its late sample.
    pub fn input_ns(&self, bus: &SharedBus) -> Option<u64> {
        if !self.wake.on_input {
            return None;
        }
        bus.borrow().light.next_event_ns(self.light)
    }

    /// The loop.
    pub fn node(&self) -> &DaemonNode {
        &self.node
    }
}

struct Ports<'a> {
    bus: &'a SharedBus,
    clock: &'a SimClock,
    latency: &'a mut LatencyModel,
    light: MemSubscriber<LightSample>,
    wheels: MemSubscriber<WheelState>,
    inputs: ModeInputs,
    /// The tick's work done: the poll's time plus a drawn cost, fixed at the first stamp.
    stamp: Option<u64>,
}

impl Ports<'_> {
    fn visible(&mut self) -> u64 {
        let t = self.now_ns();
        t + self.latency.draw(Hop::BusDelivery)
    }
}

impl DaemonPorts for Ports<'_> {
    type Error = Infallible;

    fn now_ns(&mut self) -> u64 {
        let t = match self.stamp {
            Some(t) => t,
            None => {
                let t = self.clock.now_ns() + self.latency.draw(Hop::TickCost);
                self.stamp = Some(t);
                t
            }
        };
        self.clock.advance_to(t);
        self.clock.now_ns()
    }

    fn drain_light(&mut self, buf: &mut [LightSample]) -> Result<Drained, Infallible> {
        Ok(self.bus.borrow_mut().light.drain_into(self.light, self.clock.now_ns(), buf))
    }

    fn take_light_events(&mut self) -> Result<EventSummary, Infallible> {
        Ok(self.bus.borrow_mut().light.take_events(self.light, self.clock.now_ns()))
    }

    fn receive_wheels(&mut self) -> Result<Option<WheelState>, Infallible> {
        Ok(self.bus.borrow_mut().wheel_state.receive_latest(self.wheels, self.clock.now_ns()).map(|l| l.value))
    }

    fn send_command(&mut self, command: WheelCommand) -> Result<(), Infallible> {
        let t = self.visible();
        self.bus.borrow_mut().wheel_cmd.publish(command, t);
        Ok(())
    }

    fn commands_published(&self) -> u64 {
        self.bus.borrow().wheel_cmd.last_seq()
    }

    fn send_telemetry(&mut self, telemetry: EscTelemetry) -> Result<(), Infallible> {
        let t = self.visible();
        self.bus.borrow_mut().telemetry.publish(telemetry, t);
        Ok(())
    }

    fn send_estimate(&mut self, estimate: GradientEstimate) -> Result<(), Infallible> {
        // Visible at its stamp, with no delivery draw (as the mode record): a draw would shift
        // every later one, and a robot alone must stay the run from before the fleet.
        let t = self.now_ns();
        self.bus.borrow_mut().estimate.publish(estimate, t);
        Ok(())
    }

    fn drain_peers(&mut self, buf: &mut [FleetPeer]) -> Result<Drained, Infallible> {
        let now = self.clock.now_ns();
        let mut b = self.bus.borrow_mut();
        let drained = b.fleet_peer.drain_into(self.inputs.peers, now, buf);
        b.fleet_peer.take_events(self.inputs.peers, now);
        Ok(drained)
    }

    fn send_health(&mut self, health: Health) -> Result<(), Infallible> {
        let t = self.visible();
        self.bus.borrow_mut().health_of(ProcessKind::Daemon).publish(health, t);
        Ok(())
    }

    fn receive_request(&mut self) -> Result<Option<ModeRequest>, Infallible> {
        let now = self.clock.now_ns();
        let mut b = self.bus.borrow_mut();
        let request = b.mode_request.receive(self.inputs.requests, now);
        if request.is_none() {
            // As the real host: nothing waits on these events, they are drained.
            b.mode_request.take_events(self.inputs.requests, now);
        }
        Ok(request)
    }

    fn receive_manual(&mut self) -> Result<Option<(u128, ManualCommand)>, Infallible> {
        let now = self.clock.now_ns();
        let mut b = self.bus.borrow_mut();
        let command = b.manual_cmd.receive_from(self.inputs.manual, now);
        if command.is_none() {
            b.manual_cmd.take_events(self.inputs.manual, now);
        }
        Ok(command)
    }

    fn send_mode(&mut self, state: ModeState) -> Result<(), Infallible> {
        // Visible at its stamp, with no delivery draw: no process of the stack reads it, and a
        // draw would shift every later one, so a run that seeks from its start stays bit for
        // bit the run from before the modes.
        let t = self.now_ns();
        self.bus.borrow_mut().mode.publish(state, t);
        Ok(())
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        let t = self.visible();
        self.bus.borrow_mut().scan_dead(t)
    }
}
