//! The fleet link's configuration (`deploy/config/fleet-link.toml`), pure so that
//! `lightseek check-config` applies its rules without linking Zenoh: this robot's id and measured
//! start, how well it was measured, the Zenoh endpoints (explicit TCP by default: Wi-Fi
//! access points often drop multicast), TLS, and the link's rates. Every key but `robot.id`
//! and the start is optional; errors name the dotted key.

use std::path::PathBuf;

use lightseek_config::{BusPrefix, BusSection, ConfigError, LogLevel};
use lightseek_tb3::{Pose, SENSOR_OFFSET_M};
use serde::Deserialize;

use crate::link::LinkParams;

/// Which point of the robot the start was measured at.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reference {
    /// The wheel axle's midpoint (odometry's origin).
    #[default]
    Axle,
    /// The light sensor.
    Sensor,
}

/// `[robot]`: who this robot is and where it started, as measured with a tape.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSection {
    /// The robot's id in the fleet, 1-65535 (0: not set, refused).
    pub id: u16,
    /// Shared-frame x of the measured point.
    pub x_m: f64,
    /// Shared-frame y of the measured point.
    pub y_m: f64,
    /// Heading from the shared x axis, counter-clockwise, degrees.
    pub heading_deg: f64,
    /// Which point was measured.
    pub reference: Reference,
    /// The sensor's distance ahead of the axle.
    pub sensor_offset_m: f64,
    /// How well the start position was measured.
    pub start_position_error_m: f64,
    /// How well the start heading was measured, degrees.
    pub start_heading_error_deg: f64,
    /// How far the true wheel radius may be off the nominal, as a fraction.
    pub wheel_radius_error: f64,
}

impl Default for RobotSection {
    fn default() -> Self {
        RobotSection {
            id: 0,
            x_m: 0.0,
            y_m: 0.0,
            heading_deg: 0.0,
            reference: Reference::Axle,
            sensor_offset_m: SENSOR_OFFSET_M,
            start_position_error_m: 0.02,
            start_heading_error_deg: 1.0,
            wheel_radius_error: 0.02,
        }
    }
}

/// Zenoh's session mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    /// Peer to peer over the listed endpoints (no router needed).
    #[default]
    Peer,
    /// Through a router (`zenohd`) at the `connect` endpoints.
    Client,
}

/// `[zenoh.tls]`: Zenoh's TLS (`transport.link.tls` in its own config). Used for `tls/`
/// endpoints; with `enable_mtls` each side proves itself with a certificate, which access
/// control can then name (docs/fleet.md, "Security").
#[derive(Debug, Clone, Default, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TlsSection {
    /// The CA that signs every robot's certificate.
    pub root_ca_certificate: Option<PathBuf>,
    /// This robot's certificate for the endpoints it listens on.
    pub listen_certificate: Option<PathBuf>,
    /// Its private key.
    pub listen_private_key: Option<PathBuf>,
    /// This robot's certificate for the endpoints it connects to (mutual TLS).
    pub connect_certificate: Option<PathBuf>,
    /// Its private key.
    pub connect_private_key: Option<PathBuf>,
    /// Require a certificate from the other side too.
    pub enable_mtls: bool,
}

/// `[zenoh]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZenohSection {
    /// Peer (default) or client of a router.
    pub mode: ZenohMode,
    /// Endpoints to listen on (`tcp/0.0.0.0:7447`, `tls/0.0.0.0:7447`).
    pub listen: Vec<String>,
    /// Endpoints to connect to (the other robots, or the router).
    pub connect: Vec<String>,
    /// Multicast scouting (off: explicit endpoints; many access points drop multicast).
    pub multicast_scouting: bool,
    /// A Zenoh JSON5 config file read first (access control, more transport settings); the
    /// keys above are set over it.
    pub config_file: Option<PathBuf>,
    /// TLS.
    pub tls: TlsSection,
}

impl Default for ZenohSection {
    fn default() -> Self {
        ZenohSection {
            mode: ZenohMode::Peer,
            listen: vec!["tcp/0.0.0.0:7447".to_owned()],
            connect: Vec::new(),
            multicast_scouting: false,
            config_file: None,
            tls: TlsSection::default(),
        }
    }
}

/// `[link]`: rates and ages.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkSection {
    /// Fleet messages per second (and one at every found or mode change).
    pub rate_hz: f64,
    /// Messages, and this robot's own records, older than this are not used.
    pub max_age_ms: u64,
    /// A peer not heard from for this long leaves the table.
    pub forget_after_s: f64,
}

impl Default for LinkSection {
    fn default() -> Self {
        LinkSection { rate_hz: 10.0, max_age_ms: 1000, forget_after_s: 5.0 }
    }
}

/// The file as written.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// tracing filter.
    pub log_level: LogLevel,
    /// `[bus]`.
    pub bus: BusSection,
    /// `[robot]`.
    pub robot: RobotSection,
    /// `[zenoh]`.
    pub zenoh: ZenohSection,
    /// `[link]`.
    pub link: LinkSection,
}

/// The checked configuration. Only [`Config::validate`] builds it.
#[derive(Debug, Clone)]
pub struct Valid {
    /// The bus prefix.
    pub bus: BusPrefix,
    /// tracing filter.
    pub log_level: String,
    /// The link's parameters.
    pub params: LinkParams,
    /// Between two fleet messages.
    pub period_ns: u64,
    /// `[zenoh]` as given (checked).
    pub zenoh: ZenohSection,
}

/// Endpoint schemes this build has (TCP and TLS only).
const SCHEMES: [&str; 2] = ["tcp/", "tls/"];

impl Config {
    /// Checks every value; errors name the key.
    pub fn validate(self) -> Result<Valid, ConfigError> {
        let r = &self.robot;
        if r.id == 0 {
            return Err(ConfigError::invalid("robot.id", r.id, "must be set, 1-65535 (this robot's id in the fleet)"));
        }
        for (key, v) in [("robot.x_m", r.x_m), ("robot.y_m", r.y_m)] {
            if !(v.is_finite() && v.abs() <= 1000.0) {
                return Err(ConfigError::invalid(key, v, "must be finite, within 1000 m"));
            }
        }
        if !(r.heading_deg.is_finite() && r.heading_deg.abs() <= 360.0) {
            return Err(ConfigError::invalid("robot.heading_deg", r.heading_deg, "must be in [-360, 360]"));
        }
        if !(r.sensor_offset_m.is_finite() && r.sensor_offset_m > 0.0 && r.sensor_offset_m < 1.0) {
            return Err(ConfigError::invalid("robot.sensor_offset_m", r.sensor_offset_m, "must be in (0, 1)"));
        }
        for (key, v, max) in [
            ("robot.start_position_error_m", r.start_position_error_m, 1.0),
            ("robot.start_heading_error_deg", r.start_heading_error_deg, 30.0),
            ("robot.wheel_radius_error", r.wheel_radius_error, 0.2),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(ConfigError::invalid(key, v, format!("must be in [0, {max}]")));
            }
        }
        let l = &self.link;
        if !(l.rate_hz.is_finite() && (0.5..=100.0).contains(&l.rate_hz)) {
            return Err(ConfigError::invalid("link.rate_hz", l.rate_hz, "must be in [0.5, 100]"));
        }
        if !(50..=60_000).contains(&l.max_age_ms) {
            return Err(ConfigError::invalid("link.max_age_ms", l.max_age_ms, "must be in [50, 60000]"));
        }
        if !(l.forget_after_s.is_finite() && (0.1..=3600.0).contains(&l.forget_after_s)) {
            return Err(ConfigError::invalid("link.forget_after_s", l.forget_after_s, "must be in [0.1, 3600]"));
        }
        let z = &self.zenoh;
        for (key, list) in [("zenoh.listen", &z.listen), ("zenoh.connect", &z.connect)] {
            for e in list {
                if !SCHEMES.iter().any(|s| e.starts_with(s)) || !e.contains(':') {
                    return Err(ConfigError::invalid(
                        key,
                        e,
                        "each endpoint is tcp/<host>:<port> or tls/<host>:<port> (this build has TCP and TLS only)",
                    ));
                }
            }
        }
        if z.mode == ZenohMode::Client && z.connect.is_empty() {
            return Err(ConfigError::invalid("zenoh.connect", "[]", "client mode needs the router's endpoint"));
        }
        if z.listen.is_empty() && z.connect.is_empty() && !z.multicast_scouting {
            return Err(ConfigError::invalid(
                "zenoh.connect",
                "[]",
                "with nothing to listen on, nothing to connect to and no scouting, no robot is ever found",
            ));
        }
        let uses_tls = z.listen.iter().chain(&z.connect).any(|e| e.starts_with("tls/"));
        if uses_tls && z.tls.root_ca_certificate.is_none() {
            return Err(ConfigError::invalid(
                "zenoh.tls.root_ca_certificate",
                "none",
                "tls/ endpoints need the fleet's CA",
            ));
        }
        if z.listen.iter().any(|e| e.starts_with("tls/"))
            && (z.tls.listen_certificate.is_none() || z.tls.listen_private_key.is_none())
        {
            return Err(ConfigError::invalid(
                "zenoh.tls.listen_certificate",
                "none",
                "listening on tls/ needs this robot's certificate and private key",
            ));
        }
        if z.tls.enable_mtls && (z.tls.connect_certificate.is_none() || z.tls.connect_private_key.is_none()) {
            return Err(ConfigError::invalid(
                "zenoh.tls.connect_certificate",
                "none",
                "mutual TLS needs this robot's certificate and private key to connect with",
            ));
        }
        let heading_rad = r.heading_deg.to_radians();
        let start = match r.reference {
            Reference::Axle => Pose::new(r.x_m, r.y_m, heading_rad),
            Reference::Sensor => {
                let (s, c) = heading_rad.sin_cos();
                Pose::new(r.x_m - r.sensor_offset_m * c, r.y_m - r.sensor_offset_m * s, heading_rad)
            }
        };
        let mut params = LinkParams::new(r.id, start);
        params.sensor_offset_m = r.sensor_offset_m;
        params.start_position_error_m = r.start_position_error_m;
        params.start_heading_error_rad = r.start_heading_error_deg.to_radians();
        params.wheel_radius_error = r.wheel_radius_error;
        params.max_age_ns = l.max_age_ms * 1_000_000;
        params.forget_after_ns = (l.forget_after_s * 1e9).round() as u64;
        Ok(Valid {
            bus: self.bus.prefix,
            log_level: self.log_level.as_str().to_owned(),
            params,
            period_ns: (1e9 / l.rate_hz).round() as u64,
            zenoh: self.zenoh,
        })
    }
}
