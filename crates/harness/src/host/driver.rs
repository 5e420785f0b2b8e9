//! The sensor-driver's loop ([`lightseek_sensor_driver::node::DriverNode`]) on the in-memory bus and the
//! light line's host end.

use std::convert::Infallible;
use std::io;

use lightseek_bus::{Health, LightSample, ProcessKind};
use lightseek_device::LightPort;
use lightseek_runtime::Wake;
use lightseek_sensor_driver::config::Settings;
use lightseek_sensor_driver::link::OpenPortError;
use lightseek_sensor_driver::node::{DriverNode, DriverPoll};
use lightseek_sensor_driver::ports::DriverPorts;

use crate::clock::SimClock;
use crate::latency::LatencyModel;
use crate::serial::HostEnd;
use crate::stack_bus::SharedBus;

/// The port path the harness's driver reports in its logs.
pub const LIGHT_PORT: &str = "harness:light";

/// The sensor-driver process.
#[derive(Debug)]
pub struct DriverHost {
    node: DriverNode,
    light: LightLine,
    latency: LatencyModel,
    wake: Wake,
    exited: bool,
}

impl DriverHost {
    /// Starts the process at the clock's time on the host end `port`.
    pub fn start(settings: &Settings, port: HostEnd, bus: &SharedBus, clock: &SimClock, latency: LatencyModel) -> Self {
        let now = clock.now_ns();
        let mut b = bus.borrow_mut();
        b.light.open_publisher();
        b.health_of(ProcessKind::SensorDriver).open_publisher();
        DriverHost {
            node: DriverNode::new(settings, now),
            light: LightLine { end: port, open: false },
            latency,
            wake: Wake::at(now),
            exited: false,
        }
    }

    /// One poll at the clock's time; `None` once the process exited (its port never opened).
    pub fn poll(&mut self, bus: &SharedBus, clock: &SimClock) -> Option<Wake> {
        if self.exited {
            return None;
        }
        let now = clock.now_ns();
        let mut ports = Ports { bus, clock, latency: &mut self.latency, light: &mut self.light };
        match self.node.poll(now, &mut ports) {
            DriverPoll::Wake(w) | DriverPoll::Ready(w) => {
                self.wake = w;
                Some(w)
            }
            DriverPoll::Exit(_) => {
                self.exited = true;
                None
            }
        }
    }

    /// A clean stop: the port closes, Stopping goes out, the publishers leave.
    pub fn stop(&mut self, bus: &SharedBus, clock: &SimClock) {
        let now = clock.now_ns();
        let mut ports = Ports { bus, clock, latency: &mut self.latency, light: &mut self.light };
        self.node.stop(now, &mut ports);
        let t = clock.now_ns();
        let mut b = bus.borrow_mut();
        b.light.close_publisher(t);
        b.health_of(ProcessKind::SensorDriver).close_publisher(t);
    }

    /// SIGKILL: the port closes (the kernel does that), the publishers die unannounced.
    pub fn kill(&mut self, bus: &SharedBus) {
        self.light.end.close();
        bus.borrow_mut().kill(ProcessKind::SensorDriver);
    }

    /// When input ends the current wait early: the next byte on the light line.
    pub fn input_ns(&self) -> Option<u64> {
        if !self.wake.on_input || !self.light.open {
            return None;
        }
        self.light.end.line().borrow().next_to_host_ns()
    }

    /// The loop.
    pub fn node(&self) -> &DriverNode {
        &self.node
    }
}

/// The light line's host end as the driver's port: opened while the cable is in, read
/// without waiting.
#[derive(Debug)]
struct LightLine {
    end: HostEnd,
    /// The driver has it open.
    open: bool,
}

impl LightPort for LightLine {
    type OpenError = OpenPortError;

    fn open_port(&mut self) -> Result<(), OpenPortError> {
        match self.end.open() {
            Ok(()) => {
                self.open = true;
                Ok(())
            }
            Err(_) => Err(OpenPortError::Missing { port: LIGHT_PORT.to_owned() }),
        }
    }

    fn read_port(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.end.read_now(buf)
    }

    fn close_port(&mut self) {
        self.end.close();
        self.open = false;
    }

    fn port_name(&self) -> &str {
        LIGHT_PORT
    }
}

struct Ports<'a> {
    bus: &'a SharedBus,
    clock: &'a SimClock,
    latency: &'a mut LatencyModel,
    light: &'a mut LightLine,
}

impl DriverPorts for Ports<'_> {
    type Error = Infallible;
    type Light = LightLine;

    fn light_port(&mut self) -> &mut LightLine {
        self.light
    }

    fn send_sample(&mut self, sample: LightSample) -> Result<(), Infallible> {
        let t = super::delivered_ns(self.clock, self.latency);
        self.bus.borrow_mut().light.publish(sample, t);
        Ok(())
    }

    fn send_health(&mut self, health: Health) -> Result<(), Infallible> {
        let t = super::delivered_ns(self.clock, self.latency);
        self.bus.borrow_mut().health_of(ProcessKind::SensorDriver).publish(health, t);
        Ok(())
    }

    fn now_ns(&mut self) -> u64 {
        self.clock.now_ns()
    }
}
