//! The receiving end of the wake-up benchmark, run as a separate process
//! (`lightseek-lab bench peer ...`, re-executed from the bench binary): it blocks, wakes on each
//! message, records `now - t_read_ns` and, on the stop mark, writes its histogram
//! (HdrHistogram V2 encoding) to stdout.

use std::io::{Read, Write};
use std::os::unix::net::UnixListener;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use hdrhistogram::Histogram;
use hdrhistogram::serialization::{Serializer, V2Serializer};
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{LightSample, ServiceNames, TopicSubscriber, create_node};
use lightseek_runtime::clock::monotonic_ns;

use super::stats;
use super::wire::{self, MESSAGE_BYTES, Mark};

/// Line a peer prints once it is ready to receive.
pub(crate) const READY: &str = "ready";
/// A peer that hears nothing for this long assumes the bench is gone and exits.
const IDLE_LIMIT: Duration = Duration::from_secs(20);

/// Hidden peer roles.
#[derive(clap::Subcommand, Debug)]
pub(crate) enum PeerCommand {
    /// iceoryx2 subscriber blocked on its listener.
    WakeIceoryx2 {
        /// Bus prefix the bench publishes under.
        #[arg(long)]
        prefix: String,
    },
    /// Unix stream socket server blocked in read.
    WakeUds {
        /// Socket path to listen on (removed once connected).
        #[arg(long)]
        socket: PathBuf,
    },
}

pub(crate) fn run(cmd: &PeerCommand) -> Result<()> {
    let h = match cmd {
        PeerCommand::WakeIceoryx2 { prefix } => iceoryx2_peer(prefix)?,
        PeerCommand::WakeUds { socket } => uds_peer(socket)?,
    };
    let mut bytes = Vec::new();
    V2Serializer::new().serialize(&h, &mut bytes).map_err(|e| anyhow::anyhow!("serialising the histogram: {e:?}"))?;
    let mut out = std::io::stdout().lock();
    out.write_all(&bytes)?;
    out.flush()?;
    Ok(())
}

fn ready() -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{READY}")?;
    out.flush()?;
    Ok(())
}

/// Records one message; returns true on the stop mark.
fn record(h: &mut Histogram<u64>, s: &LightSample, now_ns: u64) -> bool {
    match Mark::from_value(s.value) {
        Mark::Measure => {
            h.saturating_record(now_ns.saturating_sub(s.t_read_ns).max(1));
            false
        }
        Mark::Warmup => false,
        Mark::Stop => true,
    }
}

fn iceoryx2_peer(prefix: &str) -> Result<Histogram<u64>> {
    let names = ServiceNames::new(prefix)?;
    let node = create_node("lightseek-bench-peer", SignalHandlingMode::Disabled)?;
    let sub = TopicSubscriber::open(&node, names.light())?;
    let mut h = stats::new_histogram()?;
    ready()?;
    let mut last_heard = Instant::now();
    loop {
        let events = sub.wait_events(Duration::from_millis(200))?;
        let mut got = false;
        while let Some(s) = sub.receive()? {
            got = true;
            if record(&mut h, &s, monotonic_ns()) {
                return Ok(h);
            }
        }
        if got || !events.is_empty() {
            last_heard = Instant::now();
        } else if last_heard.elapsed() > IDLE_LIMIT {
            bail!("no message for {} s", IDLE_LIMIT.as_secs());
        }
    }
}

fn uds_peer(socket: &std::path::Path) -> Result<Histogram<u64>> {
    let listener = UnixListener::bind(socket).with_context(|| format!("binding {}", socket.display()))?;
    ready()?;
    let (mut stream, _) = listener.accept().context("accepting the bench's connection")?;
    drop(listener);
    std::fs::remove_file(socket).ok(); // connected: the name is no longer needed (the bench may have removed it)
    stream.set_read_timeout(Some(IDLE_LIMIT))?;
    let mut h = stats::new_histogram()?;
    let mut buf = [0u8; MESSAGE_BYTES];
    loop {
        match stream.read_exact(&mut buf) {
            Ok(()) => {
                let now = monotonic_ns();
                if record(&mut h, &wire::decode(&buf), now) {
                    return Ok(h);
                }
            }
            // The bench closed its end: report what was recorded.
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(h),
            Err(e) => return Err(e).context("reading from the bench"),
        }
    }
}
