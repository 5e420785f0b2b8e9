//! The ROS 2 bridge's configuration (`deploy/config/ros2.toml`): a TOML file where every key
//! is optional, CLI flags over it, then one validation pass whose errors name the key.
//! Everything that lets the network move the robot is off by default (`cmd_vel.enabled`,
//! `services.enabled`; docs/security.md).

use std::net::IpAddr;

use lightseek_bus::ServiceNames;
use lightseek_core::{DiffDriveGeometry, DriveLimits};
use lightseek_runtime::ConfigError;
use serde::Deserialize;

use crate::gate::GateRules;
use crate::light::LightModel;
use crate::names::Names;
use lightseek_runtime::config::{BusSection, LogLevel};

/// The largest ROS_DOMAIN_ID ROS 2 accepts (its port arithmetic leaves none above).
pub const MAX_DOMAIN_ID: u16 = 232;

/// How services are laid out on DDS: each RMW does it its own way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ServiceMappingConfig {
    /// Fast DDS's (ROS 2's default RMW, rmw_fastrtps_cpp): the request id in inline QoS.
    Enhanced,
    /// rmw_cyclonedds_cpp's: the request id at the head of the payload.
    Cyclone,
    /// The RPC-over-DDS basic mapping (a header struct in the payload).
    Basic,
}

/// `[ros]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RosConfig {
    /// The DDS domain (ROS_DOMAIN_ID). Unset: the `ROS_DOMAIN_ID` environment variable, else 0.
    pub domain_id: Option<u16>,
    /// Namespace for topics, services and frames (`tb3_0`: `/tb3_0/odom`, frame
    /// `tb3_0/odom`); empty for none.
    pub namespace: String,
    /// The ROS node's name.
    pub node_name: String,
    /// Addresses of the interfaces DDS may use (multicast and advertised locators); empty
    /// for all, as ROS 2 does.
    pub interfaces: Vec<String>,
    /// How services look on the wire; match the RMW of the ROS 2 side.
    pub service_mapping: ServiceMappingConfig,
}

impl Default for RosConfig {
    fn default() -> Self {
        RosConfig {
            domain_id: None,
            namespace: String::new(),
            node_name: "lightseek".to_owned(),
            interfaces: Vec::new(),
            service_mapping: ServiceMappingConfig::Enhanced,
        }
    }
}

/// `[publish]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PublishConfig {
    /// `/odom`, `/tf` and `/joint_states` rate (turtlebot3_node's 20 Hz).
    pub rate_hz: f64,
    /// Broadcast odom -> base_footprint on `/tf` (off when another node, e.g. robot_localization,
    /// owns that transform).
    pub publish_tf: bool,
    /// `/diagnostics` and `/battery_state` rate.
    pub status_rate_hz: f64,
}

impl Default for PublishConfig {
    fn default() -> Self {
        PublishConfig { rate_hz: 20.0, publish_tf: true, status_rate_hz: 1.0 }
    }
}

/// `[illuminance]`: the light sensor's scale and noise model (the variance published).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IlluminanceConfig {
    /// lx per raw sensor unit.
    pub lux_per_raw: f64,
    /// Relative noise standard deviation.
    pub noise_rel: f64,
    /// Noise floor, lx.
    pub noise_abs_lx: f64,
}

impl Default for IlluminanceConfig {
    fn default() -> Self {
        let m = LightModel::default();
        IlluminanceConfig { lux_per_raw: m.lux_per_raw, noise_rel: m.noise_rel, noise_abs_lx: m.noise_abs_lx }
    }
}

/// `[cmd_vel]`: teleop from ROS 2.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CmdVelConfig {
    /// Subscribe `/cmd_vel` and forward it to the daemon as manual commands.
    pub enabled: bool,
    /// `geometry_msgs/TwistStamped` (Jazzy's TB3 bringup) instead of `Twist`.
    pub stamped: bool,
    /// Forward speed limit.
    pub max_linear_mps: f64,
    /// Yaw rate limit.
    pub max_angular_radps: f64,
    /// Sustained messages per second accepted.
    pub max_rate_hz: f64,
    /// Messages accepted at once above the rate.
    pub burst: u32,
    /// A publisher keeps `/cmd_vel` while it sent within this; another is refused meanwhile.
    pub owner_hold_ms: u64,
}

impl Default for CmdVelConfig {
    fn default() -> Self {
        let l = DriveLimits::TB3_BURGER;
        CmdVelConfig {
            enabled: false,
            stamped: false,
            max_linear_mps: l.max_linear_mps,
            max_angular_radps: l.max_angular_radps,
            max_rate_hz: 50.0,
            burst: 5,
            owner_hold_ms: 500,
        }
    }
}

/// `[services]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServicesConfig {
    /// Offer `start`, `pause` and `resume` (std_srvs/Trigger).
    pub enabled: bool,
    /// How long a service call waits for the daemon's answer.
    pub reply_timeout_ms: u64,
}

impl Default for ServicesConfig {
    fn default() -> Self {
        ServicesConfig { enabled: false, reply_timeout_ms: 1000 }
    }
}

/// The whole file.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// `[bus]`.
    pub bus: BusSection,
    /// `[ros]`.
    pub ros: RosConfig,
    /// `[publish]`.
    pub publish: PublishConfig,
    /// `[illuminance]`.
    pub illuminance: IlluminanceConfig,
    /// `[cmd_vel]`.
    pub cmd_vel: CmdVelConfig,
    /// `[services]`.
    pub services: ServicesConfig,
    /// tracing filter, checked as it is read ([`LogLevel`]).
    pub log_level: LogLevel,
    /// `[rt]`: SCHED_FIFO, mlockall, CPU pinning, applied by the skeleton before the process
    /// runs (default: none; the systemd unit sets the scheduler).
    pub rt: lightseek_runtime::rt::RtSettings,
}

impl lightseek_runtime::config::CommonSection for Config {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        Some(self.rt)
    }
}

/// The checked configuration. Only [`Config::validate`] builds it.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Valid {
    /// The bus services.
    pub bus: ServiceNames,
    /// The DDS domain.
    pub domain_id: u16,
    /// Topic and frame names.
    pub names: Names,
    /// The node's name.
    pub node_name: String,
    /// Interfaces DDS may use; `None` for all.
    pub interfaces: Option<Vec<IpAddr>>,
    /// The service mapping.
    pub service_mapping: ServiceMappingConfig,
    /// Odometry period.
    pub odom_period_ns: u64,
    /// Status period.
    pub status_period_ns: u64,
    /// Broadcast `/tf`.
    pub publish_tf: bool,
    /// The light model.
    pub light: LightModel,
    /// `/cmd_vel`'s gate, when accepted; with `stamped`.
    pub cmd_vel: Option<(GateRules, bool)>,
    /// The services' reply timeout, when offered.
    pub services_timeout_ns: Option<u64>,
    /// tracing filter.
    pub log_level: String,
}

fn rate_period_ns(key: &str, hz: f64, max_hz: f64) -> Result<u64, ConfigError> {
    if hz.is_finite() && hz > 0.0 && hz <= max_hz {
        Ok((1e9 / hz).round() as u64)
    } else {
        Err(ConfigError::invalid(key, hz, format!("must be > 0 and <= {max_hz} Hz")))
    }
}

fn non_negative(key: &str, v: f64) -> Result<f64, ConfigError> {
    if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(ConfigError::invalid(key, v, "must be finite and >= 0")) }
}

fn up_to(key: &str, v: f64, max: f64) -> Result<f64, ConfigError> {
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(ConfigError::invalid(key, v, format!("must be > 0 and <= {max}")))
    }
}

/// Checks a ROS namespace: `/`-separated tokens of letters, digits and `_`, none starting
/// with a digit, no `__` (ROS 2's name rules).
fn check_namespace(ns: &str) -> Result<(), ConfigError> {
    let trimmed = ns.trim_matches('/');
    if trimmed.is_empty() {
        return Ok(());
    }
    let token_ok = |t: &str| {
        !t.is_empty()
            && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !t.starts_with(|c: char| c.is_ascii_digit())
            && !t.contains("__")
    };
    if trimmed.split('/').all(token_ok) {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            "ros.namespace",
            format!("{ns:?}"),
            "must be /-separated tokens of letters, digits and _ (no token starting with a digit, no __)",
        ))
    }
}

/// RustDDS warns at length about routine discovery events (a peer without locators, a
/// multicast group it cannot leave): below error it is quiet unless the filter names it.
fn quiet_dds(filter: String) -> String {
    if filter.contains("rustdds") { filter } else { format!("{filter},rustdds=error") }
}

impl Config {
    /// Validates; `env_domain_id` is `ROS_DOMAIN_ID` from the environment, used when
    /// `ros.domain_id` is unset.
    pub fn validate(self, env_domain_id: Option<&str>) -> Result<Valid, ConfigError> {
        let bus = lightseek_runtime::config::service_names(&self.bus.prefix)?;
        let domain_id = match (self.ros.domain_id, env_domain_id) {
            (Some(d), _) => d,
            (None, Some(s)) if !s.trim().is_empty() => s.trim().parse::<u16>().map_err(|_| {
                ConfigError::invalid("ros.domain_id (from ROS_DOMAIN_ID)", s, "must be an integer 0..=232")
            })?,
            (None, _) => 0,
        };
        if domain_id > MAX_DOMAIN_ID {
            return Err(ConfigError::invalid("ros.domain_id", domain_id, format!("must be 0..={MAX_DOMAIN_ID}")));
        }
        check_namespace(&self.ros.namespace)?;
        let node_ok = |n: &str| {
            !n.is_empty()
                && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !n.starts_with(|c: char| c.is_ascii_digit())
        };
        if !node_ok(&self.ros.node_name) {
            return Err(ConfigError::invalid(
                "ros.node_name",
                format!("{:?}", self.ros.node_name),
                "must be letters, digits and _, not starting with a digit",
            ));
        }
        let interfaces = if self.ros.interfaces.is_empty() {
            None
        } else {
            let mut v = Vec::with_capacity(self.ros.interfaces.len());
            for s in &self.ros.interfaces {
                v.push(
                    s.parse::<IpAddr>()
                        .map_err(|_| ConfigError::invalid("ros.interfaces", s, "must be IP addresses"))?,
                );
            }
            Some(v)
        };
        let odom_period_ns = rate_period_ns("publish.rate_hz", self.publish.rate_hz, 100.0)?;
        let status_period_ns = rate_period_ns("publish.status_rate_hz", self.publish.status_rate_hz, 20.0)?;
        let il = &self.illuminance;
        let light = LightModel {
            lux_per_raw: lightseek_runtime::config::positive("illuminance.lux_per_raw", il.lux_per_raw)?,
            noise_rel: non_negative("illuminance.noise_rel", il.noise_rel)?,
            noise_abs_lx: non_negative("illuminance.noise_abs_lx", il.noise_abs_lx)?,
        };
        let robot = DriveLimits::TB3_BURGER;
        let c = &self.cmd_vel;
        // The one "limits only tighten" rule; the wheels' limit is the robot's (no key).
        let limits = DriveLimits {
            max_linear_mps: c.max_linear_mps,
            max_angular_radps: c.max_angular_radps,
            max_wheel_radps: robot.max_wheel_radps,
        };
        limits
            .check_tightens(&robot)
            .map_err(|e| ConfigError::invalid(&format!("cmd_vel.{}", e.field), e.value, e.to_string()))?;
        let rules = GateRules {
            limits,
            geometry: DiffDriveGeometry::TB3_BURGER,
            max_rate_hz: up_to("cmd_vel.max_rate_hz", c.max_rate_hz, 1000.0)?,
            burst: if (1..=100).contains(&c.burst) {
                c.burst
            } else {
                return Err(ConfigError::invalid("cmd_vel.burst", c.burst, "must be 1..=100"));
            },
            owner_hold_ns: if (1..=10_000).contains(&c.owner_hold_ms) {
                c.owner_hold_ms * 1_000_000
            } else {
                return Err(ConfigError::invalid("cmd_vel.owner_hold_ms", c.owner_hold_ms, "must be 1..=10000"));
            },
        };
        let s = &self.services;
        if !(1..=60_000).contains(&s.reply_timeout_ms) {
            return Err(ConfigError::invalid("services.reply_timeout_ms", s.reply_timeout_ms, "must be 1..=60000"));
        }
        Ok(Valid {
            bus,
            domain_id,
            names: Names::new(&self.ros.namespace),
            node_name: self.ros.node_name,
            interfaces,
            service_mapping: self.ros.service_mapping,
            odom_period_ns,
            status_period_ns,
            publish_tf: self.publish.publish_tf,
            light,
            cmd_vel: c.enabled.then_some((rules, c.stamped)),
            services_timeout_ns: s.enabled.then_some(s.reply_timeout_ms * 1_000_000),
            log_level: quiet_dds(self.log_level.into()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Config {
        toml::from_str(text).unwrap()
    }

    fn error(text: &str, env: Option<&str>) -> String {
        parse(text).validate(env).unwrap_err().to_string()
    }

    #[test]
    fn defaults_publish_only() {
        let v = Config::default().validate(None).unwrap();
        assert_eq!(v.domain_id, 0);
        assert!(v.cmd_vel.is_none() && v.services_timeout_ns.is_none());
        assert_eq!(v.odom_period_ns, 50_000_000);
        assert_eq!(v.status_period_ns, 1_000_000_000);
        assert!(v.publish_tf && v.interfaces.is_none());
        assert_eq!(v.names.topic("odom"), "/odom");
        assert_eq!(v.log_level, "info,rustdds=error");
        assert_eq!(parse("log_level = \"debug,rustdds=warn\"").validate(None).unwrap().log_level, "debug,rustdds=warn");
    }

    #[test]
    fn the_shipped_file_validates_to_the_defaults() {
        let text = include_str!("../../../deploy/config/ros2.toml");
        let v = parse(text).validate(None).unwrap();
        assert!(v.cmd_vel.is_none() && v.services_timeout_ns.is_none());
        assert_eq!(v.domain_id, 0);
    }

    #[test]
    fn domain_from_the_key_or_the_environment() {
        assert_eq!(Config::default().validate(Some("30")).unwrap().domain_id, 30);
        assert_eq!(parse("[ros]\ndomain_id = 7").validate(Some("30")).unwrap().domain_id, 7);
        assert!(error("[ros]\ndomain_id = 233", None).contains("`ros.domain_id` = 233"));
        assert!(error("", Some("x")).contains("ROS_DOMAIN_ID"));
    }

    #[test]
    fn errors_name_the_key() {
        assert!(error("[ros]\nnamespace = \"tb3-0\"", None).contains("`ros.namespace`"));
        assert!(error("[ros]\nnamespace = \"0tb\"", None).contains("`ros.namespace`"));
        assert!(error("[ros]\ninterfaces = [\"lo\"]", None).contains("`ros.interfaces`"));
        assert!(error("[cmd_vel]\nmax_linear_mps = 0.5", None).contains("`cmd_vel.max_linear_mps` = 0.5"));
        assert!(error("[cmd_vel]\nmax_angular_radps = nan", None).contains("`cmd_vel.max_angular_radps`"));
        assert!(error("[cmd_vel]\nburst = 0", None).contains("`cmd_vel.burst`"));
        assert!(error("[publish]\nrate_hz = 0", None).contains("`publish.rate_hz`"));
        assert!(error("[illuminance]\nnoise_rel = -1", None).contains("`illuminance.noise_rel`"));
        assert!(toml::from_str::<Config>("[cmd_vel]\nenable = true").unwrap_err().to_string().contains("enable"));
    }

    #[test]
    fn the_shared_keys_are_refused_as_read() {
        for (text, key) in [("[bus]\nprefix = \"a//b\"", "bus.prefix"), ("log_level = \"loud\"", "log_level")] {
            let e = lightseek_runtime::config::parse_config::<Config>("ros2.toml", text).unwrap_err();
            assert_eq!(e.key(), Some(key), "{text}: {e}");
        }
    }

    #[test]
    fn enabling_teleop_and_services() {
        let v = parse(
            "[ros]\nnamespace = \"tb3_0\"\ninterfaces = [\"127.0.0.1\"]\nservice_mapping = \"cyclone\"\n\
             [cmd_vel]\nenabled = true\nstamped = true\nmax_linear_mps = 0.1\n[services]\nenabled = true",
        )
        .validate(None)
        .unwrap();
        let (rules, stamped) = v.cmd_vel.unwrap();
        assert!(stamped);
        assert_eq!(rules.limits.max_linear_mps, 0.1);
        assert_eq!(rules.owner_hold_ns, 500_000_000);
        assert_eq!(v.services_timeout_ns, Some(1_000_000_000));
        assert_eq!(v.service_mapping, ServiceMappingConfig::Cyclone);
        assert_eq!(v.interfaces.unwrap(), ["127.0.0.1".parse::<IpAddr>().unwrap()]);
        assert_eq!(v.names.frame("odom"), "tb3_0/odom");
    }
}
