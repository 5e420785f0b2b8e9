//! `lightseek record`: the recorder process on the runtime's skeleton. Its config file
//! (`/etc/lightseek/record.toml` on the robot), its flags, validation, and the loop: a pure
//! bus subscriber that drains every topic each [`POLL_PERIOD`], hands every sample to the
//! [`Recorder`](crate::recorder::Recorder) and keeps the [`Sinks`] in shape.
//!
//! It can never slow or stop control: every topic has safe overflow and a publisher never
//! waits for a subscriber (docs/bus.md, QoS), so a stalled recorder only loses its own
//! oldest samples (counted as `lost`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use lightseek_bus::iceoryx2::port::subscriber::Subscriber;
use lightseek_bus::iceoryx2::prelude::{Config, Node, NodeBuilder, NodeName, SignalHandlingMode};
use lightseek_bus::{
    Battery, Endpoint, EscTelemetry, FleetPeer, GroundTruth, Health, Ipc, LightSample, ManualCommand, ModeRequest,
    ModeState, NodeError, OpenError, ProcessKind, ReceiveError, ServiceNames, Topic, WheelCommand, WheelState, open,
};
use lightseek_runtime::{ConfigError, Exit, ExitReason, Process, Shutdown, Systemd};
use serde::Deserialize;
use tracing::{info, warn};

use crate::live::LiveOptions;
use crate::recorder::{ChannelError, Counts, Recorder};
use crate::sinks::{SinkError, SinkOptions, Sinks};
use lightseek_runtime::config::{BusPrefix, BusSection, LogLevel};

/// The robot's state directory for recordings (systemd's `StateDirectory=lightseek`).
pub const DEFAULT_DIR: &str = "/var/lib/lightseek/recordings";
/// The live view's default port (the Foxglove app's default).
pub const DEFAULT_LIVE_PORT: u16 = 8765;
/// The daemon's config file on the robot, stored in each recording for replay.
pub const DEFAULT_DAEMON_CONFIG: &str = "/etc/lightseek/lightseekd.toml";

/// `lightseek record`'s flags (each overrides the config key it names).
#[derive(Debug, Clone, Default, clap::Parser)]
#[command(name = "lightseek record", about = "Record every bus topic to MCAP and serve the live Foxglove view")]
pub struct RecordCli {
    /// TOML config file (keys: dir, max_file_mb, max_total_mb, daemon_config, log_level, [bus], [live], [rt]).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Overrides `dir`: where the MCAP files go.
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// Overrides `bus.prefix`.
    #[arg(long)]
    pub prefix: Option<BusPrefix>,
    /// Overrides `max_file_mb`.
    #[arg(long)]
    pub max_file_mb: Option<f64>,
    /// Overrides `max_total_mb`.
    #[arg(long)]
    pub max_total_mb: Option<f64>,
    /// Overrides `daemon_config`: the lightseekd config to store in each file (replay runs it).
    #[arg(long)]
    pub daemon_config: Option<PathBuf>,
    /// Overrides `live.bind` (e.g. 0.0.0.0 to watch from another machine on the network).
    #[arg(long)]
    pub live_bind: Option<String>,
    /// Overrides `live.port` (0: any free port).
    #[arg(long)]
    pub live_port: Option<u16>,
    /// Sets `live.enabled = false`: no WebSocket server.
    #[arg(long)]
    pub no_live: bool,
}

/// `[live]`.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LiveSection {
    /// Serve the Foxglove WebSocket protocol (read-only: no client publishing, services or
    /// parameters).
    pub enabled: bool,
    /// Address to bind: `127.0.0.1` (default) is this machine only; `0.0.0.0` every interface.
    pub bind: String,
    /// TCP port.
    pub port: u16,
}

impl Default for LiveSection {
    fn default() -> Self {
        LiveSection { enabled: true, bind: "127.0.0.1".into(), port: DEFAULT_LIVE_PORT }
    }
}

/// The config file as written; every key optional.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordConfig {
    /// The state directory for recordings.
    pub dir: PathBuf,
    /// A file's size cap in MB (10^6 bytes): past it the run goes on in the next part.
    pub max_file_mb: f64,
    /// The directory's cap in MB: the oldest recordings are deleted to stay under it.
    pub max_total_mb: f64,
    /// The daemon's config file, stored in each recording (a missing file is a warning).
    pub daemon_config: PathBuf,
    /// Tracing filter (`RUST_LOG` wins), checked as it is read ([`LogLevel`]).
    pub log_level: LogLevel,
    /// The bus.
    pub bus: BusSection,
    /// The live view.
    pub live: LiveSection,
    /// `[rt]`: SCHED_FIFO, mlockall, CPU pinning, applied by the skeleton before the process
    /// runs (default: none; the systemd unit sets the scheduler).
    pub rt: lightseek_runtime::rt::RtSettings,
}

impl lightseek_runtime::config::CommonSection for RecordConfig {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        Some(self.rt)
    }
}

impl Default for RecordConfig {
    fn default() -> Self {
        RecordConfig {
            dir: DEFAULT_DIR.into(),
            max_file_mb: 64.0,
            max_total_mb: 2048.0,
            daemon_config: DEFAULT_DAEMON_CONFIG.into(),
            log_level: LogLevel::default(),
            bus: BusSection::default(),
            live: LiveSection::default(),
            rt: lightseek_runtime::rt::RtSettings::default(),
        }
    }
}

/// The validated config the recorder runs on.
#[derive(Debug, Clone)]
pub struct ValidRecordConfig {
    names: ServiceNames,
    sinks: SinkOptions,
    daemon_config: Option<PathBuf>,
    log_level: String,
}

impl ValidRecordConfig {
    /// For the in-process recorder (`lightseek demo`): record `names` into `dir` (if any),
    /// serve `live` (if any), with `daemon_config` (lightseekd's TOML) stored in the file.
    pub fn in_process(
        names: ServiceNames,
        dir: Option<PathBuf>,
        live: Option<LiveOptions>,
        daemon_config: Option<String>,
    ) -> Self {
        let mut metadata = BTreeMap::new();
        metadata.insert("prefix".into(), names.prefix().to_owned());
        if let Some(text) = daemon_config {
            metadata.insert("daemon_config".into(), text);
        }
        ValidRecordConfig {
            names,
            sinks: SinkOptions { dir, max_file_bytes: 1 << 30, max_total_bytes: u64::MAX, live, metadata },
            daemon_config: None,
            log_level: "info".into(),
        }
    }
}

impl ValidRecordConfig {
    /// The same with other size caps (bytes; tests use small ones, below the 1 MB validation
    /// floor).
    pub fn with_caps(mut self, max_file_bytes: u64, max_total_bytes: u64) -> Self {
        self.sinks.max_file_bytes = max_file_bytes;
        self.sinks.max_total_bytes = max_total_bytes;
        self
    }
}

fn mb(key: &str, value: f64) -> Result<u64, ConfigError> {
    if value.is_finite() && value >= 1.0 {
        Ok((value * 1e6) as u64)
    } else {
        Err(ConfigError::invalid(key, value, "must be >= 1 (MB)"))
    }
}

/// Validates a config: sizes, live address (`log_level` and `bus.prefix` were checked as
/// they were read).
pub fn validate(config: RecordConfig) -> Result<ValidRecordConfig, ConfigError> {
    let names = lightseek_runtime::config::service_names(&config.bus.prefix)?;
    let max_file_bytes = mb("max_file_mb", config.max_file_mb)?;
    let max_total_bytes = mb("max_total_mb", config.max_total_mb)?;
    if max_total_bytes < max_file_bytes {
        return Err(ConfigError::invalid(
            "max_total_mb",
            config.max_total_mb,
            format!("must be >= max_file_mb ({})", config.max_file_mb),
        ));
    }
    if config.dir.as_os_str().is_empty() {
        return Err(ConfigError::invalid("dir", "\"\"", "must not be empty"));
    }
    if config.live.enabled && config.live.bind.trim().is_empty() {
        return Err(ConfigError::invalid("live.bind", "\"\"", "must be an address such as 127.0.0.1"));
    }
    let live = config.live.enabled.then(|| LiveOptions { host: config.live.bind.clone(), port: config.live.port });
    let mut metadata = BTreeMap::new();
    metadata.insert("prefix".into(), names.prefix().to_owned());
    Ok(ValidRecordConfig {
        names,
        sinks: SinkOptions { dir: Some(config.dir), max_file_bytes, max_total_bytes, live, metadata },
        daemon_config: (!config.daemon_config.as_os_str().is_empty()).then_some(config.daemon_config),
        log_level: config.log_level.into(),
    })
}

/// Why the recorder stopped.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The iceoryx2 node could not be created.
    #[error("creating the iceoryx2 node: {0}")]
    Node(#[from] NodeError),
    /// A subscriber could not be opened.
    #[error("opening {0}")]
    Open(#[from] OpenError),
    /// Receiving failed.
    #[error("{0}")]
    Receive(#[from] ReceiveError),
    /// The channels could not be created.
    #[error("{0}")]
    Channel(#[from] ChannelError),
    /// The file or live view could not start.
    #[error("{0}")]
    Sink(#[from] SinkError),
}

impl ExitReason for RecordError {
    fn exit(&self) -> Exit {
        match self {
            RecordError::Sink(_) | RecordError::Channel(_) => Exit::Fault,
            _ => Exit::Bus,
        }
    }
}

/// The recorder as a [`Process`].
pub struct RecordProcess;

impl Process for RecordProcess {
    type Cli = RecordCli;
    type Config = RecordConfig;
    type Valid = ValidRecordConfig;
    type Error = RecordError;

    fn config_path(cli: &RecordCli) -> Option<&Path> {
        cli.config.as_deref()
    }

    fn apply_cli(config: &mut RecordConfig, cli: &RecordCli) {
        if let Some(d) = &cli.dir {
            config.dir = d.clone();
        }
        if let Some(p) = &cli.prefix {
            config.bus.prefix = p.clone();
        }
        if let Some(m) = cli.max_file_mb {
            config.max_file_mb = m;
        }
        if let Some(m) = cli.max_total_mb {
            config.max_total_mb = m;
        }
        if let Some(d) = &cli.daemon_config {
            config.daemon_config = d.clone();
        }
        if let Some(b) = &cli.live_bind {
            config.live.bind = b.clone();
        }
        if let Some(p) = cli.live_port {
            config.live.port = p;
        }
        if cli.no_live {
            config.live.enabled = false;
        }
    }

    fn validate(config: RecordConfig, _cli: &RecordCli) -> Result<ValidRecordConfig, ConfigError> {
        validate(config)
    }

    fn log_level(valid: &ValidRecordConfig) -> &str {
        &valid.log_level
    }

    fn run(mut valid: ValidRecordConfig, shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), RecordError> {
        if let Some(path) = valid.daemon_config.take() {
            match std::fs::read_to_string(&path) {
                Ok(text) => {
                    valid.sinks.metadata.insert("daemon_config".into(), text);
                }
                Err(e) => warn!(
                    "{}: {e}; recordings will not say which controller ran (replay then needs --preset)",
                    path.display()
                ),
            }
        }
        let mut ready = || systemd.ready();
        let counts = record(&valid, &|| shutdown.requested(), &mut ready, &mut |_| {})?;
        systemd.stopping();
        info!(lost = counts.lost(), telemetry = counts.telemetry.recorded, "recorder stopped");
        Ok(())
    }
}

/// What [`record`] reports once it is serving.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Started {
    /// The live view's port, if serving.
    pub live_port: Option<u16>,
    /// The first file, if recording to disk.
    pub file: Option<PathBuf>,
}

/// A subscriber without a listener: the recorder polls, so no publisher sends it a
/// wake-up per sample (one `sendto` less per publish in the daemon and the drivers).
struct Poll<T: Topic> {
    sub: Subscriber<Ipc, T, ()>,
    service: Arc<str>,
}

impl<T: Topic> Poll<T> {
    fn open(node: &Node<Ipc>, endpoint: &Endpoint<T>, buffer: usize) -> Result<Self, OpenError> {
        Ok(Poll {
            sub: open::open_subscriber_with_buffer(node, endpoint, buffer)?,
            service: endpoint.data_name().as_str().into(),
        })
    }

    fn receive(&self) -> Result<Option<T>, ReceiveError> {
        match self.sub.receive() {
            Ok(s) => Ok(s.map(|s| *s.payload())),
            Err(source) => Err(ReceiveError::Receive { service: Arc::clone(&self.service), source }),
        }
    }
}

struct Subs {
    light: Poll<LightSample>,
    wheel_cmd: Poll<WheelCommand>,
    wheel_state: Poll<WheelState>,
    telemetry: Poll<EscTelemetry>,
    truth: Poll<GroundTruth>,
    health: Vec<Poll<Health>>,
    mode: Poll<ModeState>,
    mode_request: Poll<ModeRequest>,
    manual_cmd: Poll<ManualCommand>,
    battery: Poll<Battery>,
    fleet_peer: Poll<FleetPeer>,
}

impl Subs {
    fn drain(&self, rec: &mut Recorder) -> Result<(), ReceiveError> {
        // Inputs first, then what the daemon made of them.
        while let Some(s) = self.light.receive()? {
            rec.light(&s);
        }
        while let Some(w) = self.wheel_state.receive()? {
            rec.wheel_state(&w);
        }
        while let Some(t) = self.telemetry.receive()? {
            rec.telemetry(&t);
        }
        while let Some(c) = self.wheel_cmd.receive()? {
            rec.wheel_cmd(&c);
        }
        while let Some(g) = self.truth.receive()? {
            rec.ground_truth(&g);
        }
        for h in &self.health {
            while let Some(x) = h.receive()? {
                rec.health(&x);
            }
        }
        while let Some(r) = self.mode_request.receive()? {
            rec.mode_request(&r);
        }
        while let Some(c) = self.manual_cmd.receive()? {
            rec.manual_cmd(&c);
        }
        while let Some(m) = self.mode.receive()? {
            rec.mode(&m);
        }
        while let Some(b) = self.battery.receive()? {
            rec.battery(&b);
        }
        while let Some(p) = self.fleet_peer.receive()? {
            rec.fleet_peer(&p);
        }
        Ok(())
    }
}

fn max_buffer<T: Topic>() -> usize {
    T::QOS.data.subscriber_max_buffer_size
}

/// Expired publisher connections each subscriber keeps (a publisher that left with samples
/// still undelivered). iceoryx2's default, 128 slots of ~3.6 KB, is 470 KB per subscriber:
/// 4.2 MB of the recorder's nine. The recorder copies every sample out at once (it never
/// holds a borrow) and drains every [`POLL_PERIOD`], so a few are plenty; iceoryx2 wants at
/// least `subscriber_max_borrowed_samples` (2).
const EXPIRED_CONNECTIONS: usize = 4;

/// The recorder's node: as `lightseek_bus::create_node`, with a small expired-connection buffer.
fn recorder_node() -> Result<Node<Ipc>, NodeError> {
    let name = "lightseek-record";
    // As create_node: no warning about running without a config file.
    lightseek_bus::iceoryx2::prelude::set_log_level_from_env_or(lightseek_bus::iceoryx2::prelude::LogLevel::Error);
    let mut config = Config::global_config().clone();
    config.defaults.publish_subscribe.subscriber_expired_connection_buffer = EXPIRED_CONNECTIONS;
    let node_name = NodeName::new(name).map_err(|source| NodeError::InvalidName { name: name.to_owned(), source })?;
    NodeBuilder::new()
        .name(&node_name)
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|source| NodeError::Create { name: name.to_owned(), source })
}

/// How often the recorder drains its subscribers. Polling instead of waking per sample
/// (four topics at 50-100 Hz) is most of the recorder's CPU budget (docs/recording.md); the
/// largest buffer's time (32 light samples at the sensor's 50 Hz, 64 records at 100 Hz) is
/// 30 times this, so a poll can run 600 ms late before anything is lost.
pub const POLL_PERIOD: Duration = Duration::from_millis(20);

/// The recorder's loop until `stop()` is true: subscribes to every topic of `cfg`'s prefix,
/// calls `ready` once serving and `started` with where it serves, and returns the counts.
/// `lightseek record` runs it as a process; `lightseek demo` in a thread of its own.
pub fn record(
    cfg: &ValidRecordConfig,
    stop: &dyn Fn() -> bool,
    ready: &mut dyn FnMut(),
    started: &mut dyn FnMut(Started),
) -> Result<Counts, RecordError> {
    let node = recorder_node()?;
    let n = &cfg.names;
    // Every topic with the largest buffer its QoS allows: the most a busy machine may delay us.
    let subs = Subs {
        light: Poll::open(&node, n.light(), max_buffer::<LightSample>())?,
        wheel_cmd: Poll::open(&node, n.wheel_cmd(), max_buffer::<WheelCommand>())?,
        wheel_state: Poll::open(&node, n.wheel_state(), max_buffer::<WheelState>())?,
        telemetry: Poll::open(&node, n.telemetry(), max_buffer::<EscTelemetry>())?,
        truth: Poll::open(&node, n.ground_truth(), max_buffer::<GroundTruth>())?,
        health: ProcessKind::ALL
            .into_iter()
            .map(|k| Poll::open(&node, n.health(k), max_buffer::<Health>()))
            .collect::<Result<_, _>>()?,
        mode: Poll::open(&node, n.mode(), max_buffer::<ModeState>())?,
        mode_request: Poll::open(&node, n.mode_request(), max_buffer::<ModeRequest>())?,
        manual_cmd: Poll::open(&node, n.manual_cmd(), max_buffer::<ManualCommand>())?,
        battery: Poll::open(&node, n.battery(), max_buffer::<Battery>())?,
        fleet_peer: Poll::open(&node, n.fleet_peer(), max_buffer::<FleetPeer>())?,
    };
    let ctx = foxglove::Context::new();
    let mut rec = Recorder::new(&ctx)?;
    let mut sinks = Sinks::start(&ctx, cfg.sinks.clone())?;
    rec.set_clock(sinks.clock());
    info!(
        prefix = %n.prefix(), file = ?sinks.current_file(), live_port = ?sinks.live_port(),
        "lightseek record running"
    );
    started(Started { live_port: sinks.live_port(), file: sinks.current_file().map(Path::to_path_buf) });
    ready();
    // On a fixed grid, so a slow drain does not stretch the period.
    let mut next = Instant::now();
    while !stop() {
        if let Err(e) = subs.drain(&mut rec) {
            sinks.finish();
            return Err(e.into());
        }
        sinks.maintain(&mut rec);
        next += POLL_PERIOD;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
    subs.drain(&mut rec)?;
    let counts = rec.counts();
    let files = sinks.finish();
    info!(files = ?files, "recordings closed");
    drop(Arc::clone(&ctx));
    Ok(counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bind_loopback() {
        let v = validate(RecordConfig::default()).unwrap();
        let live = v.sinks.live.unwrap();
        assert_eq!((live.host.as_str(), live.port), ("127.0.0.1", 8765));
        assert_eq!(v.sinks.max_file_bytes, 64_000_000);
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = validate(RecordConfig { max_file_mb: 0.5, ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("max_file_mb"), "{e}");
        let e = validate(RecordConfig { max_total_mb: 10.0, ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("max_total_mb"), "{e}");
    }

    #[test]
    fn the_shared_keys_are_refused_as_read() {
        for (text, key) in [("[bus]\nprefix = \"a//b\"", "bus.prefix"), ("log_level = \"\"", "log_level")] {
            let e = lightseek_runtime::config::parse_config::<RecordConfig>("record.toml", text).unwrap_err();
            assert_eq!(e.key(), Some(key), "{text}: {e}");
        }
    }
}
