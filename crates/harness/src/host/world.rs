//! The simulated world's loop ([`lightseek_tb3_sim::node::WorldNode`]: physics, the fake light board
//! and the emulated motor device) on the light and motor lines' device ends and the in-memory
//! bus. Ground truth goes to the bus and to the host's own record, which the harness judges.

use std::io;

use lightseek_bus::payload::GroundTruth;
use lightseek_bus::{Health, ProcessKind};
use lightseek_runtime::Wake;
use lightseek_tb3_sim::node::{RunSummary, WorldError, WorldNode, WorldPoll, WorldPorts, WorldSettings};

use crate::clock::SimClock;
use crate::latency::LatencyModel;
use crate::serial::DeviceEnd;
use crate::stack_bus::SharedBus;

/// The world process and its device ends.
#[derive(Debug)]
pub struct WorldHost {
    node: WorldNode,
    light: DeviceEnd,
    motor: DeviceEnd,
    latency: LatencyModel,
    wake: Wake,
    done: bool,
    last_truth: Option<GroundTruth>,
    polls: u64,
}

/// Why the world stopped a run: a bug in an emulator (its control table refused its own item).
pub type WorldFailure = WorldError<io::Error>;

impl WorldHost {
    /// The world at the clock's time, its lines' device ends.
    ///
    /// # Errors
    /// The emulated motor device cannot boot.
    pub fn start(
        settings: WorldSettings,
        light: DeviceEnd,
        motor: DeviceEnd,
        bus: &SharedBus,
        clock: &SimClock,
        latency: LatencyModel,
    ) -> Result<Self, WorldFailure> {
        let now = clock.now_ns();
        {
            let mut b = bus.borrow_mut();
            b.ground_truth.open_publisher();
            b.health_of(ProcessKind::Sim).open_publisher();
        }
        let node = WorldNode::new(settings, now)?;
        Ok(WorldHost { node, light, motor, latency, wake: Wake::at(now), done: false, last_truth: None, polls: 0 })
    }

    /// One poll at the clock's time; `None` once the run's duration passed.
    ///
    /// # Errors
    /// An emulator bug.
    pub fn poll(&mut self, bus: &SharedBus, clock: &SimClock) -> Result<Option<Wake>, WorldFailure> {
        if self.done {
            return Ok(None);
        }
        let now = clock.now_ns();
        self.polls += 1;
        let (node, mut ports) = self.split(bus, clock);
        match node.poll(now, &mut ports)? {
            WorldPoll::Wait(w) => {
                self.wake = w;
                Ok(Some(w))
            }
            WorldPoll::Done => {
                self.done = true;
                Ok(None)
            }
        }
    }

    /// Ends the run: the last Health record; what the run did.
    ///
    /// # Errors
    /// An emulator bug.
    pub fn stop(&mut self, bus: &SharedBus, clock: &SimClock) -> Result<RunSummary, WorldFailure> {
        let now = clock.now_ns();
        let (node, mut ports) = self.split(bus, clock);
        let summary = node.stop(now, &mut ports);
        self.done = true;
        summary
    }

    /// When input ends the current wait early: the next byte the motor host wrote.
    pub fn input_ns(&self, motor_next_ns: Option<u64>) -> Option<u64> {
        if self.wake.on_input { motor_next_ns } else { None }
    }

    /// The loop and its ports, borrowed apart.
    fn split<'a>(&'a mut self, bus: &'a SharedBus, clock: &'a SimClock) -> (&'a mut WorldNode, Ports<'a>) {
        let ports = Ports {
            bus,
            clock,
            latency: &mut self.latency,
            light: &mut self.light,
            motor: &mut self.motor,
            last_truth: &mut self.last_truth,
        };
        (&mut self.node, ports)
    }

    /// Polls so far (a bridge transaction polls the world too).
    pub fn polls(&self) -> u64 {
        self.polls
    }

    /// The wake the loop asked for last.
    pub fn wake(&self) -> Wake {
        self.wake
    }

    /// The loop (the world, its devices' counters).
    pub fn node(&self) -> &WorldNode {
        &self.node
    }

    /// The newest ground-truth record.
    pub fn last_truth(&self) -> Option<&GroundTruth> {
        self.last_truth.as_ref()
    }
}

struct Ports<'a> {
    bus: &'a SharedBus,
    clock: &'a SimClock,
    latency: &'a mut LatencyModel,
    light: &'a mut DeviceEnd,
    motor: &'a mut DeviceEnd,
    last_truth: &'a mut Option<GroundTruth>,
}

impl WorldPorts for Ports<'_> {
    type Error = io::Error;
    type Light = DeviceEnd;
    type Motor = DeviceEnd;

    fn light(&mut self) -> &mut DeviceEnd {
        self.light
    }

    fn motor(&mut self) -> &mut DeviceEnd {
        self.motor
    }

    fn now_ns(&mut self) -> u64 {
        self.clock.now_ns()
    }

    fn send_truth(&mut self, row: &GroundTruth) -> Result<(), io::Error> {
        let t = super::delivered_ns(self.clock, self.latency);
        let seq = self.bus.borrow_mut().ground_truth.publish(*row, t);
        let mut row = *row;
        row.seq = seq;
        *self.last_truth = Some(row);
        Ok(())
    }

    fn send_health(&mut self, health: &Health) -> Result<(), io::Error> {
        let t = super::delivered_ns(self.clock, self.latency);
        self.bus.borrow_mut().health_of(ProcessKind::Sim).publish(*health, t);
        Ok(())
    }

    fn line_written(&mut self, _device_seq: u32, _t_ns: u64) -> Result<(), io::Error> {
        Ok(())
    }

    fn command_received(&mut self, _t_ns: u64) -> Result<(), io::Error> {
        Ok(())
    }

    fn flush_logs(&mut self) -> Result<(), io::Error> {
        Ok(())
    }

    fn keep_alive(&mut self) {}
}
