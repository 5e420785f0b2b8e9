//! The driver proper, without the process around it: the reconnect state, the parser and
//! the sample mapping; one [`Driver::step`] reads what the port has (or makes one reconnect
//! attempt when it is due) and publishes what it completes. It reads no clock: decisions use
//! the `now_ns` it is given, time stamps come from [`DriverPorts::now_ns`].

use lightseek_bus::LightFlags;
use lightseek_device::{Backoff, LightPort};
use lightseek_lux::{Event, LineParser, ParserConfig, ParserStats, Record};
use tracing::{debug, info, warn};

use crate::health::{DriverCounters, LinkState};
use crate::link::{LinkLost, OpenPortError, ReadOutcome, classify_read};
use crate::ports::DriverPorts;
use crate::stream::SampleStream;

/// Bytes taken per read: a few lines at 115200 baud. Reused for every read.
pub const READ_CHUNK_LEN: usize = 512;

/// What one step did.
#[derive(Debug)]
pub enum Step {
    /// Bytes were read and parsed.
    Data {
        /// How many.
        bytes: usize,
    },
    /// The port had nothing.
    Idle,
    /// The port was opened (first time or after a loss).
    Connected,
    /// The link dropped; a reconnect is scheduled.
    Lost(LinkLost),
    /// A reopen attempt failed; the next is scheduled.
    OpenFailed(OpenPortError),
    /// Disconnected and the next attempt is not due until `until_ns`.
    Waiting {
        /// Time of the next attempt.
        until_ns: u64,
    },
}

/// Reads, parses, publishes, reconnects.
#[derive(Debug)]
pub struct Driver {
    connected: bool,
    /// When to reopen after a loss or a failed open (its next attempt is only consulted
    /// while disconnected).
    backoff: Backoff,
    /// True once bytes arrived on the current connection (then the backoff resets).
    got_data: bool,
    /// True while a disconnect is being reported, so it is logged once.
    outage_logged: bool,
    parser: LineParser,
    stream: SampleStream,
    counters: DriverCounters,
    /// Past this time without a valid sample the open port counts as silent.
    silent_after_ns: u64,
    buf: [u8; READ_CHUNK_LEN],
}

/// An open port with no valid sample for this long is reported as silent.
pub const SILENT_AFTER_NS: u64 = 1_000_000_000;
/// The same after the port opened or the board announced a boot: opening the port resets
/// an Uno or Nano, whose bootloader waits about a second before the sketch starts.
pub const SILENT_AFTER_BOOT_NS: u64 = 3_000_000_000;

impl Driver {
    /// A driver that has not opened anything yet.
    pub fn new(parser: ParserConfig, backoff: Backoff) -> Self {
        Self {
            connected: false,
            backoff,
            got_data: false,
            outage_logged: false,
            parser: LineParser::new(parser),
            stream: SampleStream::new(),
            counters: DriverCounters::default(),
            silent_after_ns: 0,
            buf: [0; READ_CHUNK_LEN],
        }
    }

    /// Tries to open the port now. On success the stream restarts (parser state dropped,
    /// next sample flagged `FIRST_AFTER_RESET`); on failure the next attempt is scheduled
    /// and nothing is logged (the caller decides: exit at startup, or keep waiting).
    pub fn try_connect<P: DriverPorts>(&mut self, now_ns: u64, ports: &mut P) -> Result<(), OpenPortError> {
        let port = ports.light_port();
        match port.open_port() {
            Ok(()) => {
                self.connected = true;
                if self.counters.opens > 0 {
                    self.counters.reconnects = self.counters.reconnects.saturating_add(1);
                    info!(port = port.port_name(), "serial port reopened");
                } else {
                    info!(port = port.port_name(), "serial port open");
                }
                self.counters.opens = self.counters.opens.saturating_add(1);
                self.parser.reset_stream();
                self.stream.on_connect();
                self.got_data = false;
                self.outage_logged = false;
                self.silent_after_ns = now_ns.saturating_add(SILENT_AFTER_BOOT_NS);
                Ok(())
            }
            Err(e) => {
                self.schedule_attempt(now_ns);
                Err(e)
            }
        }
    }

    fn schedule_attempt(&mut self, now_ns: u64) {
        self.backoff.failed(now_ns);
    }

    /// Logs a failed reopen: the first of an outage at warn, the rest at debug.
    fn log_open_failure(&mut self, e: &OpenPortError) {
        if self.outage_logged {
            debug!("{e}; retrying");
        } else {
            warn!(
                "{e}; retrying every {}..{} ms",
                self.backoff.first_ns() / 1_000_000,
                self.backoff.max_ns() / 1_000_000
            );
            self.outage_logged = true;
        }
    }

    /// One unit of work at `now_ns`: a read of what the port has when connected, else a
    /// reconnect attempt when it is due.
    pub fn step<P: DriverPorts>(&mut self, now_ns: u64, ports: &mut P) -> Step {
        if !self.connected {
            if !self.backoff.is_due(now_ns) {
                return Step::Waiting { until_ns: self.backoff.next_attempt_ns() };
            }
            return match self.try_connect(now_ns, ports) {
                Ok(()) => Step::Connected,
                Err(e) => {
                    self.log_open_failure(&e);
                    Step::OpenFailed(e)
                }
            };
        }
        let result = ports.light_port().read_port(&mut self.buf);
        match classify_read(result) {
            ReadOutcome::Data(n) => {
                let n = n.min(self.buf.len());
                let t_read_ns = ports.now_ns();
                self.publish_chunk(n, now_ns, t_read_ns, ports);
                if !self.got_data {
                    self.got_data = true;
                    self.backoff.reset();
                }
                Step::Data { bytes: n }
            }
            ReadOutcome::Idle => Step::Idle,
            ReadOutcome::Lost(lost) => {
                self.drop_link(now_ns, &lost, ports);
                Step::Lost(lost)
            }
        }
    }

    /// Parses one chunk read at `now_ns` (the decision time: silence deadlines) and stamped
    /// `t_read_ns` (the samples' read time).
    fn publish_chunk<P: DriverPorts>(&mut self, n: usize, now_ns: u64, t_read_ns: u64, ports: &mut P) {
        let Self { parser, stream, counters, buf, silent_after_ns, .. } = self;
        let chunk = buf.get(..n).unwrap_or_default();
        parser.push_bytes(chunk, &mut |event| {
            if matches!(event, Event::Line(Record::Boot { .. })) {
                *silent_after_ns = now_ns.saturating_add(SILENT_AFTER_BOOT_NS);
            }
            let Some(mut sample) = stream.on_event(&event, t_read_ns) else { return };
            *silent_after_ns = now_ns.saturating_add(SILENT_AFTER_NS);
            sample.t_publish_ns = ports.now_ns();
            match ports.send_sample(sample) {
                Ok(()) => {
                    counters.samples_published = counters.samples_published.saturating_add(1);
                    if sample.flags.contains(LightFlags::AFTER_GAP) {
                        counters.gap_samples = counters.gap_samples.saturating_add(1);
                    }
                }
                Err(e) => {
                    if counters.publish_errors == 0 {
                        warn!("cannot publish light sample: {e}");
                    }
                    counters.publish_errors = counters.publish_errors.saturating_add(1);
                }
            }
        });
    }

    fn drop_link<P: DriverPorts>(&mut self, now_ns: u64, lost: &LinkLost, ports: &mut P) {
        let port = ports.light_port();
        port.close_port();
        self.connected = false;
        if matches!(lost, LinkLost::Read(_)) {
            self.counters.read_errors = self.counters.read_errors.saturating_add(1);
        }
        self.schedule_attempt(now_ns);
        warn!(port = port.port_name(), "serial port lost ({lost}); reconnecting");
        // The loss itself was just logged; the failed reopen attempts that follow need not be.
        self.outage_logged = true;
    }

    /// True while the port is open.
    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// When the next reopen attempt is due, while disconnected.
    pub fn next_attempt_ns(&self) -> Option<u64> {
        (!self.connected).then_some(self.backoff.next_attempt_ns())
    }

    /// While connected: the open port turns silent once `now_ns` passes this.
    pub fn silent_after_ns(&self) -> u64 {
        self.silent_after_ns
    }

    /// Connected, silent or not connected at `now_ns`, for health.
    pub fn link_state(&self, now_ns: u64) -> LinkState {
        match self.connected {
            false => LinkState::Disconnected,
            true if now_ns > self.silent_after_ns => LinkState::Silent,
            true => LinkState::Connected,
        }
    }

    /// The driver's counters.
    pub fn counters(&self) -> &DriverCounters {
        &self.counters
    }

    /// The parser's counters.
    pub fn parser_stats(&self) -> &ParserStats {
        self.parser.stats()
    }

    /// Flags the next published sample will carry.
    pub fn pending_flags(&self) -> LightFlags {
        self.stream.pending()
    }

    /// Closes the port (on shutdown).
    pub fn close<P: DriverPorts>(&mut self, ports: &mut P) {
        if self.connected {
            ports.light_port().close_port();
        }
        self.connected = false;
    }
}
