//! The real host's ports: the iceoryx2 publishers, the tty, CLOCK_MONOTONIC; and how the
//! host waits between polls (on the tty's input, or asleep).

use std::time::Duration;

use lightseek_bus::{Health, LightSample, SendError};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_runtime::{Wake, sleep_until_ns};

use crate::bus::BusPorts;
use crate::link::{Link, SerialOpener};
use crate::ports::DriverPorts;
use crate::sink::Sink;

/// [`DriverPorts`] on the bus and a serial port.
pub(crate) struct HostPorts {
    bus: BusPorts,
    link: Link<SerialOpener>,
}

impl HostPorts {
    /// The opened bus and a port not opened yet.
    pub(crate) fn new(bus: BusPorts, opener: SerialOpener) -> Self {
        Self { bus, link: Link::new(opener) }
    }

    /// Waits as `wake` says: on the port's input (with its timeout) when the node asked for
    /// input and a port is open, else asleep until `wake.at_ns`. The driver never spins; a
    /// spin is waited like input.
    pub(crate) fn wait(&mut self, wake: Wake) {
        match self.link.port_mut() {
            Some(port) if wake.on_input => {
                port.wait_input(Duration::from_nanos(wake.at_ns.saturating_sub(monotonic_ns())));
            }
            _ => sleep_until_ns(wake.at_ns),
        }
    }
}

impl DriverPorts for HostPorts {
    type Error = SendError;
    type Light = Link<SerialOpener>;

    fn light_port(&mut self) -> &mut Link<SerialOpener> {
        &mut self.link
    }

    fn send_sample(&mut self, sample: LightSample) -> Result<(), SendError> {
        self.bus.sample(sample)
    }

    fn send_health(&mut self, health: Health) -> Result<(), SendError> {
        self.bus.health(health)
    }

    fn now_ns(&mut self) -> u64 {
        monotonic_ns()
    }
}
