//! The daemon's loop on the bus: the real host of [`DaemonNode`]. Opens the iceoryx2 ports,
//! implements [`DaemonPorts`] on them with CLOCK_MONOTONIC for the stamps, and waits as each
//! poll says (an absolute-deadline sleep, or the light listener's events with a timeout in
//! the late wait); systemd's READY, watchdog and STOPPING stay here.

use std::sync::Arc;
use std::time::Duration;

use lightseek_bus::iceoryx2::node::Node;
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{
    Drained, EscTelemetry, EventSummary, FleetPeer, GradientEstimate, Health, Ipc, LightSample, ManualCommand,
    ModeRequest, ModeState, NameError, NodeError, OpenError, ProcessKind, ReceiveError, SendError, ServiceNames,
    TopicPublisher, TopicSubscriber, WheelCommand, WheelState, create_node,
};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_runtime::{Exit, ExitReason, Shutdown, Systemd, Wake, rt, sleep_until_ns};
use tracing::{info, warn};

use crate::mode::SenderId;
use crate::node::DaemonNode;
use crate::ports::DaemonPorts;
use crate::valid::ValidDaemonConfig;

/// Why the daemon could not run: the bus could not be opened. (Configuration errors are
/// caught by validation, before this.)
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// iceoryx2 refused a service name under the validated `bus.prefix` (the prefix passed our
    /// rule, so this should not happen).
    #[error("the bus's service names under `bus.prefix`: {0}")]
    Names(#[from] NameError),
    /// The iceoryx2 node could not be created.
    #[error("creating the iceoryx2 node: {0}")]
    Node(#[from] NodeError),
    /// A port could not be opened; `port` says which and what to check.
    #[error("{port}: {source}")]
    Open {
        /// Which port, with a hint.
        port: &'static str,
        /// The bus error, naming the service.
        source: OpenError,
    },
}

impl ExitReason for DaemonError {
    fn exit(&self) -> Exit {
        Exit::Bus
    }
}

fn opened(port: &'static str) -> impl FnOnce(OpenError) -> DaemonError {
    move |source| DaemonError::Open { port, source }
}

/// A send or receive on the bus failed (its message names the service).
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// Publishing failed.
    #[error(transparent)]
    Send(#[from] SendError),
    /// Receiving or taking events failed.
    #[error(transparent)]
    Receive(#[from] ReceiveError),
}

/// The daemon's iceoryx2 ports and node.
struct Ports {
    light: TopicSubscriber<LightSample>,
    wheels: TopicSubscriber<WheelState>,
    command: TopicPublisher<WheelCommand>,
    telemetry: TopicPublisher<EscTelemetry>,
    health: TopicPublisher<Health>,
    estimate: TopicPublisher<GradientEstimate>,
    peers: TopicSubscriber<FleetPeer>,
    mode: TopicPublisher<ModeState>,
    requests: TopicSubscriber<ModeRequest>,
    manual: TopicSubscriber<ManualCommand>,
    /// The manual topic's data service, for the raw receive's errors.
    manual_service: Arc<str>,
    /// What the late wait's `wait_events` took, for the node's next take of the light events.
    waited: Option<Result<EventSummary, ReceiveError>>,
    /// Last, so it drops after the ports (their departure events go out through it).
    node: Node<Ipc>,
}

fn open_ports(names: &ServiceNames) -> Result<Ports, DaemonError> {
    // Signals are ours (ctrlc), so iceoryx2 must not install its own handler.
    let node = create_node("lightseekd", SignalHandlingMode::Disabled)?;
    Ok(Ports {
        light: TopicSubscriber::open(&node, names.light()).map_err(opened("light subscriber"))?,
        wheels: TopicSubscriber::open(&node, names.wheel_state()).map_err(opened("wheel-state subscriber"))?,
        command: TopicPublisher::open(&node, names.wheel_cmd())
            .map_err(opened("wheel-command publisher (is another lightseekd running with this prefix?)"))?,
        telemetry: TopicPublisher::open(&node, names.telemetry()).map_err(opened("telemetry publisher"))?,
        health: TopicPublisher::open(&node, names.health(ProcessKind::Daemon)).map_err(opened("health publisher"))?,
        estimate: TopicPublisher::open(&node, names.estimate()).map_err(opened("estimate publisher"))?,
        peers: TopicSubscriber::open(&node, names.fleet_peer()).map_err(opened("fleet-peer subscriber"))?,
        mode: TopicPublisher::open(&node, names.mode()).map_err(opened("mode publisher"))?,
        requests: TopicSubscriber::open(&node, names.mode_request()).map_err(opened("mode-request subscriber"))?,
        manual: TopicSubscriber::open(&node, names.manual_cmd()).map_err(opened("manual-command subscriber"))?,
        manual_service: names.manual_cmd().data_name().as_str().into(),
        waited: None,
        node,
    })
}

impl Ports {
    /// Waits as the node asked: until `wake.at_ns`, or in the late wait (`on_input`) until
    /// then or the light topic's next event, whichever is first.
    fn wait(&mut self, wake: Wake) {
        if !wake.on_input {
            sleep_until_ns(wake.at_ns);
            return;
        }
        let now = monotonic_ns();
        if now < wake.at_ns {
            self.waited = Some(self.light.wait_events(Duration::from_nanos(wake.at_ns - now)));
        }
    }
}

impl DaemonPorts for Ports {
    type Error = BusError;

    fn now_ns(&mut self) -> u64 {
        monotonic_ns()
    }

    fn drain_light(&mut self, buf: &mut [LightSample]) -> Result<Drained, BusError> {
        Ok(self.light.drain_into(buf)?)
    }

    fn take_light_events(&mut self) -> Result<EventSummary, BusError> {
        match self.waited.take() {
            Some(waited) => Ok(waited?),
            None => Ok(self.light.take_events()?),
        }
    }

    fn receive_wheels(&mut self) -> Result<Option<WheelState>, BusError> {
        Ok(self.wheels.receive_latest()?.map(|w| w.value))
    }

    fn send_command(&mut self, command: WheelCommand) -> Result<(), BusError> {
        self.command.send(command)?;
        Ok(())
    }

    fn commands_published(&self) -> u64 {
        self.command.last_seq()
    }

    fn send_telemetry(&mut self, telemetry: EscTelemetry) -> Result<(), BusError> {
        self.telemetry.send(telemetry)?;
        Ok(())
    }

    fn send_estimate(&mut self, estimate: GradientEstimate) -> Result<(), BusError> {
        self.estimate.send(estimate)?;
        Ok(())
    }

    fn drain_peers(&mut self, buf: &mut [FleetPeer]) -> Result<Drained, BusError> {
        let drained = self.peers.drain_into(buf)?;
        // Nothing waits on these events; drained so the listener's queue never fills.
        self.peers.take_events()?;
        Ok(drained)
    }

    fn send_health(&mut self, health: Health) -> Result<(), BusError> {
        self.health.send(health)?;
        Ok(())
    }

    fn receive_request(&mut self) -> Result<Option<ModeRequest>, BusError> {
        let request = self.requests.receive()?;
        if request.is_none() {
            // Nothing waits on these events; drained so the listener's queue never fills.
            self.requests.take_events()?;
        }
        Ok(request)
    }

    fn receive_manual(&mut self) -> Result<Option<(SenderId, ManualCommand)>, BusError> {
        // The raw subscriber, for the sample's publisher id: the sender's identity, which a
        // second tool cannot share by sending the same source code.
        let sample = self
            .manual
            .subscriber()
            .receive()
            .map_err(|source| ReceiveError::Receive { service: Arc::clone(&self.manual_service), source })?;
        match sample {
            Some(sample) => Ok(Some((sample.header().publisher_id().value(), *sample.payload()))),
            None => {
                self.manual.take_events()?;
                Ok(None)
            }
        }
    }

    fn send_mode(&mut self, state: ModeState) -> Result<(), BusError> {
        self.mode.send(state)?;
        Ok(())
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
    }
}

/// Runs until `shutdown` is requested: READY once the ports are open, the watchdog fed every
/// tick, STOPPING and a zero command flagged STOPPED on the way out. A stop request ends the
/// loop between ticks only, so every tick begun sends its command.
pub fn run(cfg: &ValidDaemonConfig, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), DaemonError> {
    let mut daemon = DaemonNode::new(cfg, monotonic_ns());
    let names = ServiceNames::from_prefix(cfg.prefix())?;
    let mut ports = open_ports(&names)?;
    let report = rt::apply(cfg.rt());
    for w in &report.warnings {
        warn!("{w}");
    }
    // The tick's deadline is a latency (the sample waits for it): no 50 us timer slack.
    if !rt::tight_timer_slack() {
        warn!("the kernel refused a tight timer slack: ticks may wake up to 50 us late");
    }
    info!(
        controller = %cfg.source(), rate_hz = cfg.rate_hz(), preset_dt_s = ?cfg.tuned_dt_s(),
        prefix = %cfg.prefix(),
        start_mode = ?cfg.start_mode(),
        fifo = report.fifo, mlocked = report.mlocked, pinned = report.pinned,
        "lightseekd running"
    );
    systemd.ready();

    // The first poll starts the schedule now, after the set-up.
    let mut wake = daemon.poll(monotonic_ns(), &mut ports);
    while daemon.mid_tick() || !shutdown.requested() {
        ports.wait(wake);
        let ticks = daemon.ticks();
        wake = daemon.poll(monotonic_ns(), &mut ports);
        if daemon.ticks() != ticks {
            systemd.keep_alive();
        }
    }
    systemd.stopping();
    daemon.stop(monotonic_ns(), &mut ports);
    Ok(())
}
