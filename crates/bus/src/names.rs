//! Service names, derived from one configurable prefix.
//!
//! Default prefix `lightseek` gives `lightseek/light`, `lightseek/wheel_cmd`,
//! `lightseek/wheel_state`, `lightseek/telemetry`, `lightseek/health/<process>`,
//! `lightseek/mode`, `lightseek/mode_request`, `lightseek/manual_cmd`, `lightseek/battery`,
//! `lightseek/estimate`, `lightseek/fleet_peer`, each with an
//! event service `<name>/event`. Tests use a unique prefix per test (see
//! [`ServiceNames::unique`]) so they can run in parallel against the same /dev/shm.

use core::fmt;
use core::marker::PhantomData;
use core::sync::atomic::{AtomicU64, Ordering};

use iceoryx2::prelude::ServiceName;
use iceoryx2::service::service_name::ServiceNameError;

use crate::payload::{
    Battery, EscTelemetry, FleetPeer, GradientEstimate, GroundTruth, Health, LightSample, ManualCommand, ModeRequest,
    ModeState, ProcessKind, WheelCommand, WheelState,
};
use crate::topic::Topic;

pub use lightseek_config::prefix::{BusPrefix, DEFAULT_PREFIX, MAX_PREFIX_LEN, PrefixError, validate_prefix};

/// Suffix of every topic's event service.
pub const EVENT_SUFFIX: &str = "event";

/// Why the names under a prefix could not be made: the prefix breaks our rule
/// ([`validate_prefix`], lightseek-config's), or iceoryx2 refused a derived name (should not
/// happen for a prefix the rule accepts).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NameError {
    /// The prefix breaks the rule.
    #[error(transparent)]
    Prefix(#[from] PrefixError),
    /// iceoryx2 rejected a derived service name.
    #[error("service name {name:?} rejected by iceoryx2: {source}")]
    Iceoryx {
        /// The rejected name.
        name: String,
        /// The iceoryx2 error.
        source: ServiceNameError,
    },
}

/// The two service names of one topic, typed by its payload.
pub struct Endpoint<T: Topic> {
    data: ServiceName,
    event: ServiceName,
    _payload: PhantomData<fn() -> T>,
}

impl<T: Topic> Endpoint<T> {
    fn new(base: &str) -> Result<Self, NameError> {
        Ok(Self {
            data: service_name(base)?,
            event: service_name(&format!("{base}/{EVENT_SUFFIX}"))?,
            _payload: PhantomData,
        })
    }

    /// Name of the publish-subscribe service.
    pub fn data_name(&self) -> &ServiceName {
        &self.data
    }

    /// Name of the companion event service.
    pub fn event_name(&self) -> &ServiceName {
        &self.event
    }
}

impl<T: Topic> Clone for Endpoint<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: Topic> Copy for Endpoint<T> {}

impl<T: Topic> fmt::Debug for Endpoint<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Endpoint")
            .field("payload", &T::TYPE_NAME)
            .field("data", &self.data.as_str())
            .field("event", &self.event.as_str())
            .finish()
    }
}

fn service_name(name: &str) -> Result<ServiceName, NameError> {
    ServiceName::new(name).map_err(|source| NameError::Iceoryx { name: name.to_owned(), source })
}

/// All service names under one prefix.
#[derive(Debug, Clone)]
pub struct ServiceNames {
    prefix: String,
    light: Endpoint<LightSample>,
    wheel_cmd: Endpoint<WheelCommand>,
    wheel_state: Endpoint<WheelState>,
    telemetry: Endpoint<EscTelemetry>,
    health: [Endpoint<Health>; ProcessKind::ALL.len()],
    ground_truth: Endpoint<GroundTruth>,
    mode: Endpoint<ModeState>,
    mode_request: Endpoint<ModeRequest>,
    manual_cmd: Endpoint<ManualCommand>,
    battery: Endpoint<Battery>,
    estimate: Endpoint<GradientEstimate>,
    fleet_peer: Endpoint<FleetPeer>,
}

/// Counter that makes [`ServiceNames::unique`] prefixes distinct within one process.
static UNIQUE_COUNTER: AtomicU64 = AtomicU64::new(0);

impl ServiceNames {
    /// Names under `prefix` (validated with [`validate_prefix`]).
    pub fn new(prefix: &str) -> Result<Self, NameError> {
        Self::from_prefix(&BusPrefix::new(prefix)?)
    }

    /// Names under a prefix the rule already accepted (a validated config's).
    pub fn from_prefix(prefix: &BusPrefix) -> Result<Self, NameError> {
        let prefix = prefix.as_str();
        let health = ProcessKind::ALL.map(|kind| Endpoint::new(&format!("{prefix}/health/{}", kind.service_segment())));
        let [a, b, c, d] = health;
        Ok(Self {
            prefix: prefix.to_owned(),
            light: Endpoint::new(&format!("{prefix}/light"))?,
            wheel_cmd: Endpoint::new(&format!("{prefix}/wheel_cmd"))?,
            wheel_state: Endpoint::new(&format!("{prefix}/wheel_state"))?,
            telemetry: Endpoint::new(&format!("{prefix}/telemetry"))?,
            health: [a?, b?, c?, d?],
            ground_truth: Endpoint::new(&format!("{prefix}/ground_truth"))?,
            mode: Endpoint::new(&format!("{prefix}/mode"))?,
            mode_request: Endpoint::new(&format!("{prefix}/mode_request"))?,
            manual_cmd: Endpoint::new(&format!("{prefix}/manual_cmd"))?,
            battery: Endpoint::new(&format!("{prefix}/battery"))?,
            estimate: Endpoint::new(&format!("{prefix}/estimate"))?,
            fleet_peer: Endpoint::new(&format!("{prefix}/fleet_peer"))?,
        })
    }

    /// Names under [`DEFAULT_PREFIX`].
    pub fn with_default_prefix() -> Result<Self, NameError> {
        Self::new(DEFAULT_PREFIX)
    }

    /// Names under `<base>-<pid>-<n>`, distinct for every call in this process and from other
    /// processes: for tests that share /dev/shm and run in parallel.
    pub fn unique(base: &str) -> Result<Self, NameError> {
        let n = UNIQUE_COUNTER.fetch_add(1, Ordering::Relaxed);
        Self::new(&format!("{base}-{}-{n}", std::process::id()))
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// `<prefix>/light`: [`LightSample`] from the sensor driver.
    pub fn light(&self) -> &Endpoint<LightSample> {
        &self.light
    }

    /// `<prefix>/wheel_cmd`: [`WheelCommand`] from the daemon.
    pub fn wheel_cmd(&self) -> &Endpoint<WheelCommand> {
        &self.wheel_cmd
    }

    /// `<prefix>/wheel_state`: [`WheelState`] from the motor bridge.
    pub fn wheel_state(&self) -> &Endpoint<WheelState> {
        &self.wheel_state
    }

    /// `<prefix>/telemetry`: [`EscTelemetry`] from the daemon.
    pub fn telemetry(&self) -> &Endpoint<EscTelemetry> {
        &self.telemetry
    }

    /// `<prefix>/health/<process>`: [`Health`] of `process`.
    pub fn health(&self, process: ProcessKind) -> &Endpoint<Health> {
        let index = match process {
            ProcessKind::SensorDriver => 0,
            ProcessKind::Daemon => 1,
            ProcessKind::MotorBridge => 2,
            ProcessKind::Sim => 3,
        };
        &self.health[index]
    }

    /// `<prefix>/ground_truth`: [`GroundTruth`] from the simulator (tb3-sim) only; not part
    /// of [`all`](Self::all), which lists the services of the robot's own processes.
    pub fn ground_truth(&self) -> &Endpoint<GroundTruth> {
        &self.ground_truth
    }

    /// `<prefix>/mode`: [`ModeState`] from the daemon.
    pub fn mode(&self) -> &Endpoint<ModeState> {
        &self.mode
    }

    /// `<prefix>/mode_request`: [`ModeRequest`]s to the daemon (the cli, the ROS 2 process).
    pub fn mode_request(&self) -> &Endpoint<ModeRequest> {
        &self.mode_request
    }

    /// `<prefix>/manual_cmd`: [`ManualCommand`]s to the daemon from teleop sources.
    pub fn manual_cmd(&self) -> &Endpoint<ManualCommand> {
        &self.manual_cmd
    }

    /// `<prefix>/battery`: the OpenCR's [`Battery`] from the motor bridge.
    pub fn battery(&self) -> &Endpoint<Battery> {
        &self.battery
    }

    /// `<prefix>/estimate`: the controller's [`GradientEstimate`] from the daemon.
    pub fn estimate(&self) -> &Endpoint<GradientEstimate> {
        &self.estimate
    }

    /// `<prefix>/fleet_peer`: the other robots' [`FleetPeer`] records from the fleet link.
    pub fn fleet_peer(&self) -> &Endpoint<FleetPeer> {
        &self.fleet_peer
    }

    /// Every (data, event) service name pair, for listing and cleanup checks.
    pub fn all(&self) -> Vec<(ServiceName, ServiceName)> {
        let mut v = vec![
            (self.light.data, self.light.event),
            (self.wheel_cmd.data, self.wheel_cmd.event),
            (self.wheel_state.data, self.wheel_state.event),
            (self.telemetry.data, self.telemetry.event),
            (self.mode.data, self.mode.event),
            (self.mode_request.data, self.mode_request.event),
            (self.manual_cmd.data, self.manual_cmd.event),
            (self.battery.data, self.battery.event),
            (self.estimate.data, self.estimate.event),
            (self.fleet_peer.data, self.fleet_peer.event),
        ];
        v.extend(self.health.iter().map(|h| (h.data, h.event)));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_names() {
        let n = ServiceNames::with_default_prefix();
        assert!(n.is_ok());
        let Ok(n) = n else { return };
        assert_eq!(n.prefix(), "lightseek");
        assert_eq!(n.light().data_name().as_str(), "lightseek/light");
        assert_eq!(n.light().event_name().as_str(), "lightseek/light/event");
        assert_eq!(n.wheel_cmd().data_name().as_str(), "lightseek/wheel_cmd");
        assert_eq!(n.wheel_cmd().event_name().as_str(), "lightseek/wheel_cmd/event");
        assert_eq!(n.wheel_state().data_name().as_str(), "lightseek/wheel_state");
        assert_eq!(n.telemetry().data_name().as_str(), "lightseek/telemetry");
        assert_eq!(n.telemetry().event_name().as_str(), "lightseek/telemetry/event");
        assert_eq!(n.health(ProcessKind::SensorDriver).data_name().as_str(), "lightseek/health/sensor_driver");
        assert_eq!(n.health(ProcessKind::Daemon).data_name().as_str(), "lightseek/health/daemon");
        assert_eq!(n.health(ProcessKind::MotorBridge).event_name().as_str(), "lightseek/health/motor_bridge/event");
        assert_eq!(n.health(ProcessKind::Sim).data_name().as_str(), "lightseek/health/sim");
        assert_eq!(n.all().len(), 14);
        assert_eq!(n.estimate().data_name().as_str(), "lightseek/estimate");
        assert_eq!(n.fleet_peer().data_name().as_str(), "lightseek/fleet_peer");
        assert_eq!(n.battery().data_name().as_str(), "lightseek/battery");
        assert_eq!(n.mode().data_name().as_str(), "lightseek/mode");
        assert_eq!(n.mode_request().event_name().as_str(), "lightseek/mode_request/event");
        assert_eq!(n.manual_cmd().data_name().as_str(), "lightseek/manual_cmd");
        assert_eq!(n.ground_truth().data_name().as_str(), "lightseek/ground_truth");
        assert_eq!(n.ground_truth().event_name().as_str(), "lightseek/ground_truth/event");
    }

    #[test]
    fn custom_and_nested_prefixes() {
        let n = ServiceNames::new("robot-7/lightseek.v1_test");
        assert_eq!(
            n.map(|n| n.wheel_cmd().data_name().as_str().to_owned()),
            Ok("robot-7/lightseek.v1_test/wheel_cmd".to_owned())
        );
    }

    #[test]
    fn unique_prefixes_differ_and_contain_the_pid() {
        let a = ServiceNames::unique("lightseek-test").map(|n| n.prefix().to_owned());
        let b = ServiceNames::unique("lightseek-test").map(|n| n.prefix().to_owned());
        let (Ok(a), Ok(b)) = (a, b) else {
            panic!("unique prefixes rejected");
        };
        assert_ne!(a, b);
        assert!(a.starts_with(&format!("lightseek-test-{}-", std::process::id())), "{a}");
    }

    #[test]
    fn a_bad_prefix_is_the_rules_error() {
        assert_eq!(
            ServiceNames::new("a//b").err(),
            Some(NameError::Prefix(PrefixError::EmptySegment { prefix: "a//b".into(), index: 2 }))
        );
    }

    #[test]
    fn longest_prefix_still_fits_every_name() {
        let n = ServiceNames::new(&"p".repeat(MAX_PREFIX_LEN));
        assert!(n.is_ok(), "{n:?}");
    }

    #[test]
    fn endpoint_debug_names_payload_and_services() {
        let Ok(n) = ServiceNames::new("dbg") else {
            panic!("prefix rejected");
        };
        let s = format!("{:?}", n.light());
        assert!(s.contains("lightseek::LightSample") && s.contains("dbg/light/event"), "{s}");
    }
}
