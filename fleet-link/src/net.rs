//! The link's Zenoh side: one session with explicit endpoints, this robot's publisher and
//! liveliness token, and two subscriptions (every robot's state, every robot's token). Zenoh
//! delivers into bounded ring channels that drop the oldest when full, so a flood from the
//! network never blocks Zenoh's threads or the link's loop; publishing uses Zenoh's default
//! congestion control for a publisher, `Drop`, so a slow network never blocks the loop
//! either.

use lightseek_fleet::MESSAGE_LEN;
use lightseek_fleet::key::{ALIVE_SELECTOR, KeyKind, STATE_SELECTOR, alive_key, parse_key, state_key};
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Config, Session, Wait};

use lightseek_fleet::config::{TlsSection, ZenohMode, ZenohSection};

/// Fleet messages buffered between two passes of the loop (64 robots at 10 Hz for 0.4 s).
pub const STATE_BUFFER: usize = 256;
/// Liveliness changes buffered between two passes.
pub const ALIVE_BUFFER: usize = 128;

/// What failed on the Zenoh side, and where.
#[derive(Debug, thiserror::Error)]
pub enum NetError {
    /// The Zenoh config could not be made from `[zenoh]` (a key or the file).
    #[error("zenoh config `{key}`: {source}")]
    Config {
        /// The Zenoh config key or file.
        key: String,
        /// Zenoh's error.
        source: zenoh::Error,
    },
    /// The session did not open (an endpoint could not be listened on, TLS files, ...).
    #[error("zenoh session: {0}")]
    Open(zenoh::Error),
    /// A publisher, subscriber or token could not be declared.
    #[error("zenoh declare {what}: {source}")]
    Declare {
        /// What.
        what: &'static str,
        /// Zenoh's error.
        source: zenoh::Error,
    },
}

/// Sets Zenoh's `key` to `value`, written as JSON (which JSON5 reads).
fn set(config: &mut Config, key: &str, value: &impl serde::Serialize) -> Result<(), NetError> {
    let fail = |source| NetError::Config { key: key.to_owned(), source };
    let json = serde_json::to_string(value).map_err(|e| fail(Box::new(e)))?;
    config.insert_json5(key, &json).map_err(fail)
}

/// Zenoh's config from `[zenoh]`: its file first, then the explicit keys over it.
pub fn zenoh_config(z: &ZenohSection) -> Result<Config, NetError> {
    let mut c = match &z.config_file {
        Some(p) => Config::from_file(p).map_err(|source| NetError::Config { key: p.display().to_string(), source })?,
        None => Config::default(),
    };
    let mode = match z.mode {
        ZenohMode::Peer => "peer",
        ZenohMode::Client => "client",
    };
    set(&mut c, "mode", &mode)?;
    set(&mut c, "listen/endpoints", &z.listen)?;
    set(&mut c, "connect/endpoints", &z.connect)?;
    set(&mut c, "scouting/multicast/enabled", &z.multicast_scouting)?;
    tls(&mut c, &z.tls)?;
    Ok(c)
}

fn tls(c: &mut Config, t: &TlsSection) -> Result<(), NetError> {
    let paths = [
        ("transport/link/tls/root_ca_certificate", &t.root_ca_certificate),
        ("transport/link/tls/listen_certificate", &t.listen_certificate),
        ("transport/link/tls/listen_private_key", &t.listen_private_key),
        ("transport/link/tls/connect_certificate", &t.connect_certificate),
        ("transport/link/tls/connect_private_key", &t.connect_private_key),
    ];
    for (key, path) in paths {
        if let Some(p) = path {
            set(c, key, p)?;
        }
    }
    if t.enable_mtls {
        set(c, "transport/link/tls/enable_mtls", &true)?;
    }
    Ok(())
}

/// One received fleet sample, copied out of Zenoh's buffer into a fixed one (a longer
/// payload keeps only its length, which is its refusal).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// The robot id of a well-formed state key; `None` for any other key.
    pub key_id: Option<u16>,
    /// The payload's length.
    pub len: usize,
    buf: [u8; MESSAGE_LEN],
}

impl Received {
    fn of(s: &Sample) -> Self {
        let key_id = match parse_key(s.key_expr().as_str()) {
            Some((id, KeyKind::State)) => Some(id),
            _ => None,
        };
        let payload = s.payload();
        let len = payload.len();
        let mut buf = [0u8; MESSAGE_LEN];
        if len <= MESSAGE_LEN {
            buf[..len].copy_from_slice(&payload.to_bytes());
        }
        Received { key_id, len, buf }
    }

    /// The payload, when it is at most a version-1 message long (`None`: longer, refused by
    /// its length alone).
    pub fn bytes(&self) -> Option<&[u8]> {
        self.buf.get(..self.len)
    }
}

/// The link's Zenoh ports. Dropped in order: the token and ports before the session.
pub struct NetPorts {
    publisher: Publisher<'static>,
    states: Subscriber<RingChannelHandler<Sample>>,
    alive: Subscriber<RingChannelHandler<Sample>>,
    _token: LivelinessToken,
    session: Session,
}

impl NetPorts {
    /// Opens the session and declares this robot's publisher and token and the two
    /// subscriptions.
    pub fn open(z: &ZenohSection, robot_id: u16) -> Result<Self, NetError> {
        let session = zenoh::open(zenoh_config(z)?).wait().map_err(NetError::Open)?;
        let declare = |what| move |source| NetError::Declare { what, source };
        let publisher = session.declare_publisher(state_key(robot_id)).wait().map_err(declare("publisher"))?;
        let token = session.liveliness().declare_token(alive_key(robot_id)).wait().map_err(declare("token"))?;
        let states = session
            .declare_subscriber(STATE_SELECTOR)
            .with(RingChannel::new(STATE_BUFFER))
            .wait()
            .map_err(declare("state subscriber"))?;
        let alive = session
            .liveliness()
            .declare_subscriber(ALIVE_SELECTOR)
            .history(true)
            .with(RingChannel::new(ALIVE_BUFFER))
            .wait()
            .map_err(declare("liveliness subscriber"))?;
        Ok(NetPorts { publisher, states, alive, _token: token, session })
    }

    /// Sends one fleet message (never blocks: dropped under congestion).
    pub fn put(&self, bytes: &[u8]) -> Result<(), zenoh::Error> {
        self.publisher.put(bytes.to_vec()).wait()
    }

    /// A fleet message already received, if any.
    pub fn try_state(&self) -> Result<Option<Received>, zenoh::Error> {
        Ok(self.states.try_recv()?.map(|s| Received::of(&s)))
    }

    /// A liveliness change already received, if any: the robot id of a well-formed token key
    /// (`None` for a stranger's), and whether it appeared.
    pub fn try_alive(&self) -> Result<Option<(Option<u16>, bool)>, zenoh::Error> {
        Ok(self.alive.try_recv()?.map(|s| {
            let id = match parse_key(s.key_expr().as_str()) {
                Some((id, KeyKind::Alive)) => Some(id),
                _ => None,
            };
            (id, s.kind() == SampleKind::Put)
        }))
    }

    /// The Zenoh ids of the peers (or router) this session is connected to now.
    pub fn connected(&self) -> usize {
        let info = self.session.info();
        info.peers_zid().wait().count() + info.routers_zid().wait().count()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests: a panic is the failure report
mod tests {
    use super::*;

    #[test]
    fn the_config_carries_the_sections_keys() {
        let z = ZenohSection {
            listen: vec!["tcp/127.0.0.1:0".to_owned()],
            connect: vec!["tcp/10.0.0.2:7447".to_owned()],
            ..ZenohSection::default()
        };
        let c = zenoh_config(&z).unwrap();
        assert_eq!(c.get_json("mode").unwrap(), "\"peer\"");
        assert_eq!(c.get_json("scouting/multicast/enabled").unwrap(), "false");
        assert!(c.get_json("connect/endpoints").unwrap().contains("tcp/10.0.0.2:7447"));
    }

    #[test]
    fn the_shipped_access_control_file_is_zenohs_and_a_session_opens_with_it() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/config/zenoh-acl.json5");
        let z = ZenohSection {
            listen: vec!["tcp/127.0.0.1:0".to_owned()],
            config_file: Some(path),
            ..ZenohSection::default()
        };
        let c = zenoh_config(&z).unwrap();
        assert_eq!(c.get_json("access_control/enabled").unwrap(), "true");
        assert_eq!(c.get_json("access_control/default_permission").unwrap(), "\"deny\"");
        let session = zenoh::open(c).wait();
        assert!(session.is_ok(), "{:?}", session.err());
    }
}
