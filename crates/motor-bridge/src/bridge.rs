//! The real host of [`BridgeNode`]: iceoryx2 ports, the serial port, CLOCK_MONOTONIC and
//! systemd around the loop. It waits as each poll asks (a timed sleep, the command listener's
//! wait with a timeout, or polling the command buffer without sleeping), reads the clock, and
//! polls again; every decision is the node's.

use std::time::Duration;

use lightseek_bus::iceoryx2::prelude::{Node, SignalHandlingMode};
use lightseek_bus::{
    Battery, EventSummary, Health, Ipc, ProcessKind, ReceiveError, SendError, TopicPublisher, TopicSubscriber,
    WheelCommand, WheelState, create_node,
};
use lightseek_runtime::{Exit, Shutdown, Systemd, WaitHow, Wake, monotonic_ns, sleep_until_ns};
use tracing::{error, warn};

use crate::config::Settings;
use crate::node::{BridgeNode, Step};
use crate::ports::BridgePorts;
use crate::transport::SerialTransport;

pub use crate::node::MIN_CYCLE_NS;

/// The bus side: one subscriber, three publishers, and the node they live on (declared last so
/// it drops last).
struct BusPorts {
    commands: TopicSubscriber<WheelCommand>,
    states: TopicPublisher<WheelState>,
    health: TopicPublisher<Health>,
    battery: TopicPublisher<Battery>,
    node: Node<Ipc>,
}

fn open_bus(settings: &Settings) -> anyhow::Result<BusPorts> {
    let node = create_node("motor-bridge", SignalHandlingMode::Disabled)?;
    let names = &settings.names;
    Ok(BusPorts {
        commands: TopicSubscriber::open(&node, names.wheel_cmd())?,
        states: TopicPublisher::open(&node, names.wheel_state())?,
        health: TopicPublisher::open(&node, names.health(ProcessKind::MotorBridge))?,
        battery: TopicPublisher::open(&node, names.battery())?,
        node,
    })
}

/// Why a port operation failed; shown as the underlying error.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// Receiving or waiting on the command topic.
    #[error(transparent)]
    Receive(#[from] ReceiveError),
    /// Publishing.
    #[error(transparent)]
    Send(#[from] SendError),
    /// Opening the serial port.
    #[error(transparent)]
    Open(#[from] serialport::Error),
}

/// The node's ports on iceoryx2, the serial port and systemd.
struct Host<'a> {
    bus: BusPorts,
    settings: &'a Settings,
    shutdown: &'a Shutdown,
    systemd: Systemd,
    /// Events a wait drained, handed over with the next take.
    waited: EventSummary,
    /// A wait that failed, reported by the next take.
    wait_error: Option<ReceiveError>,
}

impl Host<'_> {
    /// Waits as `wake` says; `now_ns` is the time the poll was given.
    fn wait(&mut self, wake: Wake, now_ns: u64) {
        match (wake.how, wake.on_input) {
            (WaitHow::Spin, _) => self.spin_for_command(wake.at_ns),
            (WaitHow::Sleep, true) => {
                let timeout = Duration::from_nanos(wake.at_ns.saturating_sub(now_ns));
                match self.bus.commands.wait_events(timeout) {
                    Ok(events) => self.waited = merge(self.waited, events),
                    Err(e) => self.wait_error = Some(e),
                }
            }
            (WaitHow::Sleep, false) => {
                if wake.at_ns > now_ns {
                    sleep_until_ns(wake.at_ns);
                }
            }
        }
    }

    /// Polls the command subscriber's shared memory until a sample is there or `until_ns`.
    fn spin_for_command(&self, until_ns: u64) {
        while monotonic_ns() < until_ns {
            // An error here is the receive's to report, on the next take.
            if self.bus.commands.subscriber().has_samples().unwrap_or(true) {
                return;
            }
            std::hint::spin_loop();
        }
    }
}

/// Both drains' counts.
fn merge(a: EventSummary, b: EventSummary) -> EventSummary {
    EventSummary {
        samples_sent: a.samples_sent.saturating_add(b.samples_sent),
        publisher_connected: a.publisher_connected.saturating_add(b.publisher_connected),
        publisher_disconnected: a.publisher_disconnected.saturating_add(b.publisher_disconnected),
        publisher_dead: a.publisher_dead.saturating_add(b.publisher_dead),
        unknown: a.unknown.saturating_add(b.unknown),
    }
}

impl BridgePorts for Host<'_> {
    type Transport = SerialTransport;
    type Error = HostError;

    fn stop_requested(&mut self) -> bool {
        self.shutdown.requested()
    }

    fn take_command_events(&mut self) -> Result<EventSummary, HostError> {
        if let Some(e) = self.wait_error.take() {
            return Err(e.into());
        }
        let fresh = self.bus.commands.take_events()?;
        Ok(merge(std::mem::take(&mut self.waited), fresh))
    }

    fn receive_latest_command(&mut self) -> Result<Option<WheelCommand>, HostError> {
        Ok(self.bus.commands.receive_latest()?.map(|l| l.value))
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        self.bus.node.try_cleanup_dead_nodes().cleanups
    }

    fn send_state(&mut self, state: WheelState) -> Result<(), HostError> {
        self.bus.states.send(state)?;
        Ok(())
    }

    fn send_health(&mut self, health: Health) -> Result<(), HostError> {
        self.bus.health.send(health)?;
        Ok(())
    }

    fn battery_wanted(&mut self) -> bool {
        true
    }

    fn send_battery(&mut self, battery: Battery) -> Result<(), HostError> {
        self.bus.battery.send(battery)?;
        Ok(())
    }

    fn open_transport(&mut self) -> Result<SerialTransport, HostError> {
        Ok(SerialTransport::open(&self.settings.port, self.settings.baud)?)
    }

    fn now_ns(&mut self) -> u64 {
        monotonic_ns()
    }

    fn ready(&mut self) {
        if !lightseek_runtime::rt::tight_timer_slack() {
            warn!("the kernel refused a tight timer slack: wake-ups may be up to 50 us late");
        }
        self.systemd.ready();
    }

    fn keep_alive(&mut self) {
        self.systemd.keep_alive();
    }
}

/// Runs the bridge until a stop is requested or the bus fails; returns the exit code.
pub fn run(settings: &Settings, shutdown: &Shutdown) -> Exit {
    let bus = match open_bus(settings) {
        Ok(b) => b,
        Err(e) => {
            error!("cannot open the bus under prefix '{}': {e:#}", settings.names.prefix());
            return Exit::Bus;
        }
    };
    let mut host = Host {
        bus,
        settings,
        shutdown,
        systemd: Systemd::from_env(),
        waited: EventSummary::default(),
        wait_error: None,
    };
    let mut node = BridgeNode::new(settings, monotonic_ns());
    loop {
        let now_ns = monotonic_ns();
        match node.poll(now_ns, &mut host) {
            Step::Wake(wake) => host.wait(wake, now_ns),
            Step::Failed(exit) => return exit,
            Step::Stop(exit) => {
                host.systemd.stopping();
                node.stop(&mut host);
                return exit;
            }
        }
    }
}
