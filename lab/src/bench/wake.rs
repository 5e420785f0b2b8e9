//! One-way wake-up latency between two processes, iceoryx2 against a Unix stream socket:
//! this process sends, a peer process (see [`super::peer`]) sleeps until each message
//! arrives. Rounds alternate between the two transports so machine drift hits both alike.

use std::ffi::OsStr;
use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow, bail};
use hdrhistogram::Histogram;
use hdrhistogram::serialization::Deserializer;
use lightseek_bus::iceoryx2::prelude::SignalHandlingMode;
use lightseek_bus::{LightSample, ServiceNames, TopicPublisher, create_node};
use lightseek_runtime::clock::monotonic_ns;
use lightseek_runtime::sleep_until_ns;

use super::peer::READY;
use super::stats::Summary;
use super::wire::{self, Mark};

/// How much to measure.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WakeSettings {
    /// Recorded messages per transport.
    pub messages: u32,
    /// Messages per round before switching transport.
    pub round: u32,
    /// Unrecorded messages per transport first.
    pub warmup: u32,
    /// Gap between messages, so each one wakes a sleeping peer.
    pub period_ns: u64,
}

/// Both transports' latencies.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WakeResult {
    pub iceoryx2: Summary,
    pub uds: Summary,
}

enum PeerOutput {
    Ready,
    Done(Vec<u8>),
    Failed(String),
}

/// A peer process; killed and reaped on drop unless it finished.
struct Peer {
    child: Child,
    output: Receiver<PeerOutput>,
    what: &'static str,
}

const START_TIMEOUT: Duration = Duration::from_secs(20);
const FINISH_TIMEOUT: Duration = Duration::from_secs(10);

impl Peer {
    fn spawn<I, S>(exe: &Path, what: &'static str, args: I) -> Result<Peer>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        let mut child = Command::new(exe)
            .args(["bench", "peer"])
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .with_context(|| format!("starting the {what} peer ({})", exe.display()))?;
        let stdout = child.stdout.take().ok_or_else(|| anyhow!("{what} peer has no stdout"))?;
        let (tx, rx) = channel();
        // A send fails only when the bench stopped listening: nothing left to tell.
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            let mut line = String::new();
            match reader.read_line(&mut line) {
                Ok(_) if line.trim() == READY => {
                    tx.send(PeerOutput::Ready).ok();
                }
                Ok(_) => {
                    tx.send(PeerOutput::Failed(format!("peer said {line:?} instead of {READY:?}"))).ok();
                    return;
                }
                Err(e) => {
                    tx.send(PeerOutput::Failed(e.to_string())).ok();
                    return;
                }
            }
            let mut rest = Vec::new();
            let output = match reader.read_to_end(&mut rest) {
                Ok(_) => PeerOutput::Done(rest),
                Err(e) => PeerOutput::Failed(e.to_string()),
            };
            tx.send(output).ok();
        });
        Ok(Peer { child, output: rx, what })
    }

    fn next(&self, timeout: Duration) -> Result<PeerOutput> {
        match self.output.recv_timeout(timeout) {
            Ok(PeerOutput::Failed(e)) => bail!("{} peer failed: {e}", self.what),
            Ok(o) => Ok(o),
            Err(RecvTimeoutError::Timeout) => bail!("{} peer did not answer within {} s", self.what, timeout.as_secs()),
            Err(RecvTimeoutError::Disconnected) => bail!("{} peer's output ended", self.what),
        }
    }

    fn wait_ready(&self) -> Result<()> {
        match self.next(START_TIMEOUT)? {
            PeerOutput::Ready => Ok(()),
            _ => bail!("{} peer reported before it was ready", self.what),
        }
    }

    fn finish(mut self) -> Result<Histogram<u64>> {
        let PeerOutput::Done(bytes) = self.next(FINISH_TIMEOUT)? else {
            bail!("{} peer sent a second ready line", self.what);
        };
        let status = self.child.wait()?;
        if !status.success() {
            bail!("{} peer exited with {status}", self.what);
        }
        Deserializer::new()
            .deserialize(&mut bytes.as_slice())
            .map_err(|e| anyhow!("{} peer's histogram does not decode: {e:?}", self.what))
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            // Best effort: a peer that already exited needs neither.
            self.child.kill().ok();
            self.child.wait().ok();
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Transport {
    Iceoryx2,
    Uds,
}

fn connect(path: &Path) -> Result<UnixStream> {
    let deadline = Instant::now() + START_TIMEOUT;
    loop {
        match UnixStream::connect(path) {
            Ok(s) => return Ok(s),
            Err(e) if Instant::now() > deadline => {
                return Err(e).with_context(|| format!("connecting {}", path.display()));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(10)),
        }
    }
}

/// Runs both peers and the interleaved rounds. `run_dir` holds the socket (removed by the
/// peer once connected).
pub(crate) fn run(settings: WakeSettings, names: &ServiceNames, run_dir: &Path) -> Result<WakeResult> {
    let exe = std::env::current_exe()?;
    let ice_peer = Peer::spawn(&exe, "iceoryx2", ["wake-iceoryx2", "--prefix", names.prefix()])?;
    ice_peer.wait_ready()?;
    let node = create_node("lightseek-bench-wake", SignalHandlingMode::Disabled)?;
    let publisher: TopicPublisher<LightSample> = TopicPublisher::open(&node, names.light())?;
    let socket = run_dir.join("wake.sock");
    let uds_peer = Peer::spawn(&exe, "uds", [OsStr::new("wake-uds"), OsStr::new("--socket"), socket.as_os_str()])?;
    uds_peer.wait_ready()?;
    let mut stream = connect(&socket)?;
    std::fs::remove_file(&socket).ok(); // connected: the name is no longer needed (the peer may have removed it)

    let mut seq: u32 = 0;
    let mut deadline = monotonic_ns();
    let mut send = |t: Transport, mark: Mark| -> Result<()> {
        deadline += settings.period_ns;
        sleep_until_ns(deadline);
        seq = seq.wrapping_add(1);
        let sample = wire::stamped(mark, seq, monotonic_ns());
        match t {
            Transport::Iceoryx2 => {
                publisher.send(sample)?;
            }
            Transport::Uds => stream.write_all(&wire::encode(&sample))?,
        }
        Ok(())
    };
    for _ in 0..settings.warmup {
        send(Transport::Iceoryx2, Mark::Warmup)?;
        send(Transport::Uds, Mark::Warmup)?;
    }
    let round = settings.round.max(1);
    let mut left = settings.messages;
    while left > 0 {
        let n = left.min(round);
        for t in [Transport::Iceoryx2, Transport::Uds] {
            for _ in 0..n {
                send(t, Mark::Measure)?;
            }
        }
        left -= n;
    }
    send(Transport::Iceoryx2, Mark::Stop)?;
    send(Transport::Uds, Mark::Stop)?;
    drop(stream);
    let ice = ice_peer.finish()?;
    let uds = uds_peer.finish()?;
    Ok(WakeResult { iceoryx2: Summary::of(&ice), uds: Summary::of(&uds) })
}
