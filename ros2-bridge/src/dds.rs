//! The bridge's ROS 2 side: one DDS participant (RustDDS through ros2-client), one node,
//! the publishers, and — only when the config enables them — the `/cmd_vel` subscription
//! and the start/pause/resume services. QoS as turtlebot3_node's: reliable, volatile,
//! keep-last 10 (tf2's broadcaster keeps 100); `/cmd_vel` is read best-effort so that
//! reliable and best-effort teleops both match.

use lightseek_ros2::config::{ServiceMappingConfig, Valid};
use lightseek_ros2::msg::RosType;
use lightseek_ros2::msg::builtin::Time;
use lightseek_ros2::msg::diagnostic::DiagnosticArray;
use lightseek_ros2::msg::geometry::{Twist, TwistStamped};
use lightseek_ros2::msg::nav::Odometry;
use lightseek_ros2::msg::sensor::{BatteryState, Illuminance, JointState};
use lightseek_ros2::msg::std_srvs::{TRIGGER, TriggerRequest, TriggerResponse};
use lightseek_ros2::msg::tf2::TfMessage;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::dds::rustdds::mio1::{Interest, Registry, Token};
use ros2_client::qos::{History, WhenFull};
use ros2_client::{
    Context, MessageInfo, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, RmwRequestId,
    Server, ServiceMapping, ServiceTypeName, Subscription,
};
use serde::Serialize;

use crate::wire::Wire;

/// Why DDS could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum DdsError {
    /// The participant, a topic, a reader or a writer could not be created.
    #[error("DDS: {0}")]
    Create(String),
    /// A name ros2-client refuses.
    #[error("ROS name {0}: {1}")]
    Name(String, String),
}

fn create<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> DdsError + '_ {
    move |e| DdsError::Create(format!("{what}: {e:?}"))
}

/// The services offered, in [`DdsPorts::services`]' order.
pub const SERVICES: [&str; 3] = ["start", "pause", "resume"];

type Trigger = Server<Wire<TriggerRequest>, Wire<TriggerResponse>>;

/// The poll token of the `/cmd_vel` subscription ([`DdsPorts::register`]).
pub const CMD_VEL_TOKEN: Token = Token(1);
/// The poll token of service `i` ([`SERVICES`]) is `SERVICE_TOKEN_BASE + i`.
pub const SERVICE_TOKEN_BASE: usize = 2;

/// `/cmd_vel` in the configured form.
pub enum CmdVel {
    /// `geometry_msgs/Twist`.
    Plain(Subscription<Wire<Twist>>),
    /// `geometry_msgs/TwistStamped`.
    Stamped(Subscription<Wire<TwistStamped>>),
}

/// One `/cmd_vel` message as it arrived.
pub struct Received {
    /// The twist.
    pub twist: Twist,
    /// The header's stamp, `TwistStamped` only.
    pub stamp: Option<Time>,
    /// The sender (the DDS writer's GUID).
    pub from: [u8; 16],
}

/// The DDS ports. Publishers drop before the node and the context.
pub struct DdsPorts {
    odom: Publisher<Wire<Odometry>>,
    tf: Option<Publisher<Wire<TfMessage>>>,
    joints: Publisher<Wire<JointState>>,
    illuminance: Publisher<Wire<Illuminance>>,
    battery: Publisher<Wire<BatteryState>>,
    diagnostics: Publisher<Wire<DiagnosticArray>>,
    cmd_vel: Option<CmdVel>,
    services: Vec<Trigger>,
    _node: Node,
    _context: Context,
}

/// turtlebot3_node's QoS: reliable, volatile, keep-last `depth`.
fn reliable(depth: usize) -> QosProfile {
    QosProfile::publisher_default().reliability_reliable(WhenFull::DEFAULT).history(History::KeepLast { depth })
}

fn type_name<T: RosType>() -> MessageTypeName {
    MessageTypeName::new(T::PACKAGE, T::NAME)
}

fn name(ns: &str, base: &str) -> Result<Name, DdsError> {
    Name::new(ns, base).map_err(|e| DdsError::Name(format!("{ns}/{base}"), format!("{e:?}")))
}

fn publisher<T: RosType + Serialize>(
    node: &mut Node,
    ns: &str,
    base: &str,
    qos: QosProfile,
) -> Result<Publisher<Wire<T>>, DdsError> {
    let topic = node.create_topic(&name(ns, base)?, type_name::<T>(), &qos).map_err(create(base))?;
    node.create_publisher(&topic, None).map_err(create(base))
}

impl DdsPorts {
    /// Joins the domain and creates every endpoint the config asks for.
    pub fn open(v: &Valid) -> Result<Self, DdsError> {
        let mut builder = DomainParticipantBuilder::new(v.domain_id);
        if let Some(addrs) = &v.interfaces {
            builder = builder.with_only_networks(addrs.iter().copied());
        }
        let participant = builder.build().map_err(create("participant"))?;
        let context = Context::from_domain_participant(participant).map_err(create("context"))?;
        let ns = v.names.ros_namespace();
        let node_name =
            NodeName::new(&ns, &v.node_name).map_err(|e| DdsError::Name(v.node_name.clone(), format!("{e:?}")))?;
        // No rosout, no parameter services: nothing on the wire the bridge does not serve.
        let options = NodeOptions::new().enable_rosout(false).start_parameter_services(false);
        let mut node = context.new_node(node_name, options).map_err(create("node"))?;
        let odom = publisher::<Odometry>(&mut node, &ns, "odom", reliable(10))?;
        let tf = if v.publish_tf { Some(publisher::<TfMessage>(&mut node, &ns, "tf", reliable(100))?) } else { None };
        let joints = publisher::<JointState>(&mut node, &ns, "joint_states", reliable(10))?;
        let illuminance = publisher::<Illuminance>(&mut node, &ns, "illuminance", reliable(10))?;
        let battery = publisher::<BatteryState>(&mut node, &ns, "battery_state", reliable(10))?;
        let diagnostics = publisher::<DiagnosticArray>(&mut node, &ns, "diagnostics", reliable(10))?;
        let cmd_vel = match v.cmd_vel {
            None => None,
            Some((_, stamped)) => {
                let qos = QosProfile::subscription_default().history(History::KeepLast { depth: 10 });
                let n = name(&ns, "cmd_vel")?;
                Some(if stamped {
                    let t = node.create_topic(&n, type_name::<TwistStamped>(), &qos).map_err(create("cmd_vel"))?;
                    CmdVel::Stamped(node.create_subscription(&t, None).map_err(create("cmd_vel"))?)
                } else {
                    let t = node.create_topic(&n, type_name::<Twist>(), &qos).map_err(create("cmd_vel"))?;
                    CmdVel::Plain(node.create_subscription(&t, None).map_err(create("cmd_vel"))?)
                })
            }
        };
        let mut services = Vec::new();
        if v.services_timeout_ns.is_some() {
            let mapping = match v.service_mapping {
                ServiceMappingConfig::Enhanced => ServiceMapping::Enhanced,
                ServiceMappingConfig::Cyclone => ServiceMapping::Cyclone,
                ServiceMappingConfig::Basic => ServiceMapping::Basic,
            };
            let service_ns = if ns == "/" { format!("/{}", v.node_name) } else { format!("{ns}/{}", v.node_name) };
            for s in SERVICES {
                let server = node
                    .create_server::<Wire<TriggerRequest>, Wire<TriggerResponse>>(
                        mapping,
                        &name(&service_ns, s)?,
                        &ServiceTypeName::new(TRIGGER.0, TRIGGER.1),
                        reliable(10),
                        reliable(10),
                    )
                    .map_err(create(s))?;
                services.push(server);
            }
        }
        Ok(DdsPorts {
            odom,
            tf,
            joints,
            illuminance,
            battery,
            diagnostics,
            cmd_vel,
            services,
            _node: node,
            _context: context,
        })
    }

    /// Registers what DDS delivers (the `/cmd_vel` subscription, the services' requests) with
    /// the loop's poll, edge-triggered: [`CMD_VEL_TOKEN`], `SERVICE_TOKEN_BASE + i`. After an
    /// event, [`cmd_vel`](Self::cmd_vel) or [`call`](Self::call) until `None`.
    pub fn register(&mut self, registry: &Registry) -> std::io::Result<()> {
        match &mut self.cmd_vel {
            Some(CmdVel::Plain(s)) => registry.register(s, CMD_VEL_TOKEN, Interest::READABLE)?,
            Some(CmdVel::Stamped(s)) => registry.register(s, CMD_VEL_TOKEN, Interest::READABLE)?,
            None => {}
        }
        for (i, server) in self.services.iter_mut().enumerate() {
            registry.register(server, Token(SERVICE_TOKEN_BASE + i), Interest::READABLE)?;
        }
        Ok(())
    }

    /// Publishes odometry, its transform (when on) and the joint states. Returns how many
    /// writes failed.
    pub fn odometry(&self, odom: Odometry, tf: TfMessage, joints: JointState) -> u64 {
        let mut failed = u64::from(self.odom.publish(Wire(odom)).is_err());
        if let Some(p) = &self.tf {
            failed += u64::from(p.publish(Wire(tf)).is_err());
        }
        failed + u64::from(self.joints.publish(Wire(joints)).is_err())
    }

    /// Publishes one illuminance reading; false if the write failed.
    pub fn illuminance(&self, m: Illuminance) -> bool {
        self.illuminance.publish(Wire(m)).is_ok()
    }

    /// Publishes the battery state; false if the write failed.
    pub fn battery(&self, m: BatteryState) -> bool {
        self.battery.publish(Wire(m)).is_ok()
    }

    /// Publishes the diagnostics; false if the write failed.
    pub fn diagnostics(&self, m: DiagnosticArray) -> bool {
        self.diagnostics.publish(Wire(m)).is_ok()
    }

    /// The next `/cmd_vel` message: the twist, the header's stamp (`TwistStamped` only) and
    /// the sender. `Err` is a message that did not decode (counted by the caller).
    pub fn cmd_vel(&self) -> Option<Result<Received, ()>> {
        fn split<T>(r: ros2_client::ReadResult<Option<(Wire<T>, MessageInfo)>>) -> Option<Result<(T, [u8; 16]), ()>> {
            match r {
                Ok(Some((Wire(m), info))) => Some(Ok((m, info.publisher_gid().to_bytes16()))),
                Ok(None) => None,
                Err(_) => Some(Err(())),
            }
        }
        match self.cmd_vel.as_ref()? {
            CmdVel::Plain(s) => split(s.take()).map(|r| r.map(|(twist, from)| Received { twist, stamp: None, from })),
            CmdVel::Stamped(s) => split(s.take())
                .map(|r| r.map(|(m, from)| Received { twist: m.twist, stamp: Some(m.header.stamp), from })),
        }
    }

    /// The next call of service `i` ([`SERVICES`]); `Err` is a request that did not decode.
    pub fn call(&self, i: usize) -> Option<Result<RmwRequestId, ()>> {
        match self.services.get(i)?.receive_request() {
            Ok(Some((id, _))) => Some(Ok(id)),
            Ok(None) => None,
            Err(_) => Some(Err(())),
        }
    }

    /// Answers a call of service `i`; false if the write failed.
    pub fn answer(&self, i: usize, id: RmwRequestId, resp: TriggerResponse) -> bool {
        self.services.get(i).is_some_and(|s| s.send_response(id, Wire(resp)).is_ok())
    }

    /// How many services are offered (0 or 3).
    pub fn service_count(&self) -> usize {
        self.services.len()
    }
}
