//! The recorder's log calls: one method per bus topic. Each writes the payload to its raw
//! channel (JSON with the layout's schema) and updates the derived channels; the same calls
//! reach the MCAP file and the live WebSocket view, because both are sinks of one Foxglove
//! context ([`crate::sinks::Sinks`]).

use std::collections::VecDeque;
use std::sync::Arc;

use foxglove::messages::{FrameTransforms, PoseInFrame, PosesInFrame, SceneUpdate};
use foxglove::{Channel, Context, PartialMetadata, RawChannel, Schema};
use lightseek_bus::payload::{counters, fault};
use lightseek_bus::{
    Battery, CommandFlags, EscTelemetry, FleetPeer, GroundTruth, Health, HealthState, LightSample, ManualCommand,
    ModeRequest, ModeState, ProcessKind, TelemetryFlags, WheelCommand, WheelState,
};
use serde_json::{Value, json};

use crate::clock::ClockAnchor;
use crate::derive::{self, OdomTrack, Path};
use crate::json::{self, ObjectWriter, Recorded};
use crate::topics;

/// Path and lamp messages are re-sent at most this often.
const SLOW_PERIOD_NS: u64 = 500_000_000;
/// Light samples and wheel states kept to start a new run's file with (what the first tick
/// of a restarted daemon may have received before its first telemetry arrived).
const CARRY: usize = 64;

/// Messages per raw topic and the ones lost on the bus (`seq` gaps: the recorder fell
/// behind a buffer).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TopicCount {
    /// Messages recorded.
    pub recorded: u64,
    /// Messages missing between recorded ones.
    pub lost: u64,
    last_seq: u64,
}

impl TopicCount {
    fn saw(&mut self, seq: u64) {
        self.recorded += 1;
        if self.last_seq != 0 && seq > self.last_seq + 1 {
            self.lost += seq - self.last_seq - 1;
        }
        self.last_seq = seq;
    }
}

/// Counts per raw topic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// `light`.
    pub light: TopicCount,
    /// `wheel_cmd`.
    pub wheel_cmd: TopicCount,
    /// `wheel_state`.
    pub wheel_state: TopicCount,
    /// `telemetry`.
    pub telemetry: TopicCount,
    /// `health/*`.
    pub health: TopicCount,
    /// `ground_truth`.
    pub ground_truth: TopicCount,
    /// `mode`.
    pub modes: TopicCount,
    /// `mode_request` messages (several publishers: no gap count).
    pub mode_requests: u64,
    /// `manual_cmd` messages (several publishers: no gap count).
    pub manual_commands: u64,
    /// `battery` (the motor bridge, about 1 Hz with an OpenCR).
    pub battery: TopicCount,
    /// `fleet_peer` records drawn in the scene (the fleet link's, one sequence for all peers).
    pub fleet_peers: TopicCount,
}

impl Counts {
    /// Messages lost on all topics.
    pub fn lost(&self) -> u64 {
        [self.light, self.wheel_cmd, self.wheel_state, self.telemetry, self.ground_truth, self.modes, self.battery]
            .iter()
            .map(|c| c.lost)
            .sum()
    }
}

/// Why the recorder could not set up its channels.
#[derive(Debug, thiserror::Error)]
#[error("creating recording channel {topic}: {message}")]
pub struct ChannelError {
    /// The topic.
    pub topic: String,
    /// Foxglove's error.
    pub message: String,
}

fn raw_channel<T: Recorded>(ctx: &Arc<Context>, topic: &str) -> Result<Arc<RawChannel>, ChannelError> {
    let schema = json::schema(&T::LAYOUT);
    ctx.channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(T::LAYOUT.type_name, "jsonschema", schema.to_string().into_bytes()))
        .build_raw()
        .map_err(|e| ChannelError { topic: topic.to_owned(), message: e.to_string() })
}

fn json_channel(ctx: &Arc<Context>, topic: &str, name: &str, schema: Value) -> Result<Arc<RawChannel>, ChannelError> {
    ctx.channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(name, "jsonschema", schema.to_string().into_bytes()))
        .build_raw()
        .map_err(|e| ChannelError { topic: topic.to_owned(), message: e.to_string() })
}

fn numbers_schema(title: &str, fields: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> =
        fields.iter().map(|f| ((*f).to_owned(), json!({ "type": ["number", "boolean", "string"] }))).collect();
    json!({ "title": title, "type": "object", "properties": props })
}

fn log_json(ch: &RawChannel, value: &Value, t_ns: u64) {
    if let Ok(bytes) = serde_json::to_vec(value) {
        ch.log_with_meta(&bytes, PartialMetadata::with_log_time(t_ns));
    }
}

/// Logs `value` as JSON, written into `buf` (reused: no allocation per message).
fn log_payload<T: Recorded>(ch: &RawChannel, buf: &mut Vec<u8>, value: &T, t_ns: u64) {
    value.write_json(buf);
    ch.log_with_meta(buf, PartialMetadata::with_log_time(t_ns));
}

fn log_buf(ch: &RawChannel, buf: &[u8], t_ns: u64) {
    ch.log_with_meta(buf, PartialMetadata::with_log_time(t_ns));
}

/// The recorder's channels and derived state, on one Foxglove context.
pub struct Recorder {
    ctx: Arc<Context>,
    light: Arc<RawChannel>,
    wheel_cmd: Arc<RawChannel>,
    wheel_state: Arc<RawChannel>,
    telemetry: Arc<RawChannel>,
    ground_truth: Arc<RawChannel>,
    health: Vec<(ProcessKind, Arc<RawChannel>, Arc<RawChannel>)>,
    /// The operating modes' topics, as sent.
    mode: Arc<RawChannel>,
    mode_request: Arc<RawChannel>,
    manual_cmd: Arc<RawChannel>,
    battery: Arc<RawChannel>,
    odom_pose: Channel<PoseInFrame>,
    odom_path: Channel<PosesInFrame>,
    truth_pose: Channel<PoseInFrame>,
    truth_path_ch: Channel<PosesInFrame>,
    lamp: Channel<SceneUpdate>,
    fleet: Channel<SceneUpdate>,
    tf: Channel<FrameTransforms>,
    plot_light: Arc<RawChannel>,
    plot_esc: Arc<RawChannel>,
    plot_cmd: Arc<RawChannel>,
    odom: OdomTrack,
    truth_path: Path,
    first_truth: Option<GroundTruth>,
    last_truth: Option<GroundTruth>,
    last_slow_ns: u64,
    last_tick: u64,
    carry_light: VecDeque<LightSample>,
    carry_wheels: VecDeque<WheelState>,
    counts: Counts,
    /// Set when a telemetry record says the daemon started again (its tick counter went
    /// back): the sink starts the next run's file.
    new_run: bool,
    /// The first telemetry of a new run, until its file is open.
    held: Option<EscTelemetry>,
    /// The JSON of the message being logged.
    buf: Vec<u8>,
    /// Bus stamps (monotonic) to log times (Unix epoch): the open file's anchor.
    clock: ClockAnchor,
}

impl Recorder {
    /// Creates every channel on `ctx` (sinks added to it before or after see them all).
    pub fn new(ctx: &Arc<Context>) -> Result<Self, ChannelError> {
        let mut health = Vec::new();
        for kind in ProcessKind::ALL {
            let raw = raw_channel::<Health>(ctx, &topics::health(kind))?;
            let plot = json_channel(
                ctx,
                &topics::plot_health(kind),
                "lightseek.HealthView",
                json!({ "title": "lightseek.HealthView", "type": "object" }),
            )?;
            health.push((kind, raw, plot));
        }
        Ok(Recorder {
            light: raw_channel::<LightSample>(ctx, topics::LIGHT)?,
            wheel_cmd: raw_channel::<WheelCommand>(ctx, topics::WHEEL_CMD)?,
            wheel_state: raw_channel::<WheelState>(ctx, topics::WHEEL_STATE)?,
            telemetry: raw_channel::<EscTelemetry>(ctx, topics::TELEMETRY)?,
            ground_truth: raw_channel::<GroundTruth>(ctx, topics::GROUND_TRUTH)?,
            health,
            mode: raw_channel::<ModeState>(ctx, topics::MODE)?,
            mode_request: raw_channel::<ModeRequest>(ctx, topics::MODE_REQUEST)?,
            manual_cmd: raw_channel::<ManualCommand>(ctx, topics::MANUAL_CMD)?,
            battery: raw_channel::<Battery>(ctx, topics::BATTERY)?,
            odom_pose: ctx.channel_builder(topics::ODOM_POSE).build(),
            odom_path: ctx.channel_builder(topics::ODOM_PATH).build(),
            truth_pose: ctx.channel_builder(topics::TRUTH_POSE).build(),
            truth_path_ch: ctx.channel_builder(topics::TRUTH_PATH).build(),
            lamp: ctx.channel_builder(topics::LAMP).build(),
            fleet: ctx.channel_builder(topics::FLEET).build(),
            tf: ctx.channel_builder(topics::TF).build(),
            plot_light: json_channel(
                ctx,
                topics::PLOT_LIGHT,
                "lightseek.LightView",
                numbers_schema("lightseek.LightView", &["value", "f"]),
            )?,
            plot_esc: json_channel(
                ctx,
                topics::PLOT_ESC,
                "lightseek.EscView",
                numbers_schema(
                    "lightseek.EscView",
                    &["a_x", "a_y", "j_x", "j_y", "grad_x", "grad_y", "grad_norm", "ux_mps", "uy_mps", "f", "stale"],
                ),
            )?,
            plot_cmd: json_channel(
                ctx,
                topics::PLOT_CMD,
                "lightseek.CommandView",
                numbers_schema(
                    "lightseek.CommandView",
                    &["linear_mps", "angular_radps", "left_radps", "right_radps", "stale", "saturated", "stopped"],
                ),
            )?,
            ctx: Arc::clone(ctx),
            odom: OdomTrack::default(),
            truth_path: Path::default(),
            first_truth: None,
            last_truth: None,
            last_slow_ns: 0,
            last_tick: 0,
            carry_light: VecDeque::with_capacity(CARRY),
            carry_wheels: VecDeque::with_capacity(CARRY),
            counts: Counts::default(),
            new_run: false,
            held: None,
            buf: Vec::with_capacity(2048),
            clock: ClockAnchor::MONOTONIC,
        })
    }

    /// The context the channels live on.
    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    /// Messages recorded and lost so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Stamps every later message with `clock`'s log times (the file just opened).
    pub fn set_clock(&mut self, clock: ClockAnchor) {
        self.clock = clock;
    }

    /// The anchor log times are stamped with.
    pub fn clock(&self) -> ClockAnchor {
        self.clock
    }

    /// True (once) when the daemon restarted and a new run should start.
    pub fn take_new_run(&mut self) -> bool {
        std::mem::take(&mut self.new_run)
    }

    /// Writes the recent light samples and wheel states again (into a new run's first file:
    /// the daemon's first tick may have received them before its first telemetry came).
    pub fn replay_carry(&mut self) {
        for s in &self.carry_light {
            log_payload(&self.light, &mut self.buf, s, self.clock.log_time(light_time(s)));
        }
        for w in &self.carry_wheels {
            log_payload(&self.wheel_state, &mut self.buf, w, self.clock.log_time(w.t_ns));
        }
        if let Some(t) = self.held.take() {
            self.log_telemetry(&t);
        }
    }

    /// Starts the derived state over (odometry, paths) for a new run.
    pub fn reset_derived(&mut self) {
        self.odom = OdomTrack::default();
        self.truth_path = Path::default();
        self.first_truth = None;
        self.last_truth = None;
    }

    /// One `LightSample`.
    pub fn light(&mut self, s: &LightSample) {
        self.counts.light.saw(s.seq);
        log_payload(&self.light, &mut self.buf, s, self.clock.log_time(light_time(s)));
        if self.carry_light.len() == CARRY {
            self.carry_light.pop_front();
        }
        self.carry_light.push_back(*s);
    }

    /// One `WheelCommand`.
    pub fn wheel_cmd(&mut self, c: &WheelCommand) {
        self.counts.wheel_cmd.saw(c.seq);
        let t = self.clock.log_time(c.t_ns);
        log_payload(&self.wheel_cmd, &mut self.buf, c, t);
        ObjectWriter::new(&mut self.buf)
            .field("linear_mps", &c.linear_mps)
            .field("angular_radps", &c.angular_radps)
            .field("left_radps", &c.left_radps)
            .field("right_radps", &c.right_radps)
            .field("stale", &c.flags.contains(CommandFlags::STALE_INPUT))
            .field("saturated", &c.flags.contains(CommandFlags::SATURATED))
            .field("stopped", &c.flags.contains(CommandFlags::STOPPED))
            .finish();
        log_buf(&self.plot_cmd, &self.buf, t);
    }

    /// One `WheelState`: also the odometry pose and (at most twice a second) its path.
    pub fn wheel_state(&mut self, w: &WheelState) {
        self.counts.wheel_state.saw(w.seq);
        log_payload(&self.wheel_state, &mut self.buf, w, self.clock.log_time(w.t_ns));
        if self.carry_wheels.len() == CARRY {
            self.carry_wheels.pop_front();
        }
        self.carry_wheels.push_back(*w);
        self.odom.update(w);
        let t = self.clock.log_time(w.t_ns);
        self.odom_pose.log_with_meta(&self.odom.message(t), PartialMetadata::with_log_time(t));
        self.slow(w.t_ns);
    }

    /// One `EscTelemetry`: also the light, ESC and gradient plots. A record whose tick
    /// counter went back (a restarted daemon) is held for the next run's file
    /// ([`Recorder::take_new_run`], then [`Recorder::replay_carry`] writes it there).
    pub fn telemetry(&mut self, t: &EscTelemetry) {
        if self.counts.telemetry.recorded > 0 && t.tick < self.last_tick && !self.new_run {
            self.new_run = true;
            self.counts.telemetry.last_seq = 0;
            self.last_tick = t.tick;
            self.held = Some(*t);
            return;
        }
        self.last_tick = t.tick;
        self.log_telemetry(t);
    }

    fn log_telemetry(&mut self, t: &EscTelemetry) {
        self.counts.telemetry.saw(t.seq);
        let log_t = self.clock.log_time(t.t_ns);
        log_payload(&self.telemetry, &mut self.buf, t, log_t);
        ObjectWriter::new(&mut self.buf)
            .field("a_x", &t.a_x)
            .field("a_y", &t.a_y)
            .field("j_x", &t.j_x)
            .field("j_y", &t.j_y)
            .field("grad_x", &t.grad_x)
            .field("grad_y", &t.grad_y)
            .field("grad_norm", &t.grad_x.hypot(t.grad_y))
            .field("ux_mps", &t.ux_mps)
            .field("uy_mps", &t.uy_mps)
            .field("f", &t.f)
            .field("stale", &t.flags.contains(TelemetryFlags::STALE_INPUT))
            .finish();
        log_buf(&self.plot_esc, &self.buf, log_t);
        // The sample the tick used (a poll may have brought newer ones with it).
        if let Some(s) = self.carry_light.iter().rev().find(|s| s.t_read_ns == t.t_sample_ns).copied() {
            ObjectWriter::new(&mut self.buf).field("value", &s.value).field("f", &t.f).finish();
            log_buf(&self.plot_light, &self.buf, log_t);
        }
    }

    /// One `ModeState`.
    pub fn mode(&mut self, m: &ModeState) {
        self.counts.modes.saw(m.seq);
        log_payload(&self.mode, &mut self.buf, m, self.clock.log_time(m.t_ns));
    }

    /// One `ModeRequest` (several publishers: `seq` is per publisher, so no gap is counted).
    pub fn mode_request(&mut self, r: &ModeRequest) {
        self.counts.mode_requests += 1;
        log_payload(&self.mode_request, &mut self.buf, r, self.clock.log_time(r.t_ns));
    }

    /// One `ManualCommand` (several publishers, as requests).
    pub fn manual_cmd(&mut self, c: &ManualCommand) {
        self.counts.manual_commands += 1;
        log_payload(&self.manual_cmd, &mut self.buf, c, self.clock.log_time(c.t_ns));
    }

    /// One `Battery` reading.
    pub fn battery(&mut self, b: &Battery) {
        self.counts.battery.saw(b.seq);
        log_payload(&self.battery, &mut self.buf, b, self.clock.log_time(b.t_ns));
    }

    /// One `FleetPeer` (the fleet link's): the other robot in this robot's scene.
    pub fn fleet_peer(&mut self, p: &FleetPeer) {
        self.counts.fleet_peers.saw(p.seq);
        let t = self.clock.log_time(p.t_ns);
        self.fleet.log_with_meta(&derive::peer(p, t), PartialMetadata::with_log_time(t));
    }

    /// One `Health` record of any process.
    pub fn health(&mut self, h: &Health) {
        self.counts.health.recorded += 1;
        let Some(kind) = h.process_kind() else { return };
        let Some((_, raw, plot)) = self.health.iter().find(|(k, _, _)| *k == kind) else { return };
        let t = self.clock.log_time(h.t_ns);
        log_payload(raw.as_ref(), &mut self.buf, h, t);
        let names = counters::names(kind);
        let counters: serde_json::Map<String, Value> =
            names.iter().zip(h.counters).map(|(n, v)| (n.to_ascii_lowercase(), Value::from(v))).collect();
        let state = match h.health_state() {
            Some(HealthState::Starting) => "starting",
            Some(HealthState::Running) => "running",
            Some(HealthState::Degraded) => "degraded",
            Some(HealthState::Stopping) => "stopping",
            None => "unknown",
        };
        log_json(
            plot.as_ref(),
            &json!({ "state": state, "state_code": h.state, "fault": fault::name(h.fault), "counters": counters }),
            t,
        );
    }

    /// One `GroundTruth` (simulator): the true pose, path and lamp, and `world` -> `odom`.
    pub fn ground_truth(&mut self, g: &GroundTruth) {
        self.counts.ground_truth.saw(g.seq);
        let t = self.clock.log_time(g.t_ns);
        log_payload(&self.ground_truth, &mut self.buf, g, t);
        let meta = PartialMetadata::with_log_time(t);
        self.truth_pose.log_with_meta(
            &PoseInFrame {
                timestamp: Some(derive::stamp(t)),
                frame_id: "world".into(),
                pose: Some(derive::pose(g.x_m, g.y_m, g.theta_rad)),
            },
            meta,
        );
        self.truth_path.push(g.x_m, g.y_m, g.theta_rad);
        self.last_truth = Some(*g);
        if self.first_truth.is_none() {
            self.first_truth = Some(*g);
            self.last_slow_ns = 0;
        }
        self.slow(g.t_ns);
    }

    /// Paths, lamp and transform, at most every [`SLOW_PERIOD_NS`].
    fn slow(&mut self, t_ns: u64) {
        if t_ns < self.last_slow_ns + SLOW_PERIOD_NS {
            return;
        }
        self.last_slow_ns = t_ns;
        let t = self.clock.log_time(t_ns);
        let meta = PartialMetadata::with_log_time(t);
        if !self.odom.path.is_empty() {
            self.odom_path.log_with_meta(&self.odom.path.message(t, "odom"), meta);
        }
        if let (Some(first), Some(last)) = (&self.first_truth, &self.last_truth) {
            self.tf.log_with_meta(&derive::world_to_odom(first, t), meta);
            self.truth_path_ch.log_with_meta(&self.truth_path.message(t, "world"), meta);
            self.lamp.log_with_meta(&derive::lamp(last, t), meta);
        }
    }
}

/// When a light sample was handed to the bus (its read time if it was not stamped).
fn light_time(s: &LightSample) -> u64 {
    if s.t_publish_ns != 0 { s.t_publish_ns } else { s.t_read_ns }
}
