//! `lightseek-lab demo` records by default: the recorder's loop in a thread of the demo, on the
//! demo's bus prefix, into `<out>/recording/`, started before the stack so the file begins
//! with the daemon's first tick (what replay needs); `--live` also serves the Foxglove view.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use lightseek_bus::ServiceNames;
use lightseek_core::Design;
use lightseek_record::recorder::Counts;
use lightseek_record::{LiveOptions, Started, ValidRecordConfig};

/// The demo's recording flags.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct DemoRecordArgs {
    /// Do not record the run (by default `<out>/recording/*.mcap`).
    #[arg(long)]
    pub no_record: bool,
    /// Serve the live Foxglove WebSocket view while the demo runs.
    #[arg(long)]
    pub live: bool,
    /// Address the live view binds (127.0.0.1: this machine only).
    #[arg(long, default_value = "127.0.0.1")]
    pub live_bind: String,
    /// Port of the live view.
    #[arg(long, default_value_t = lightseek_record::process::DEFAULT_LIVE_PORT)]
    pub live_port: u16,
}

/// A recorder running in the demo.
pub(crate) struct DemoRecorder {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Result<Counts, String>>,
    started: Started,
}

/// The daemon's config as the demo starts it (`--preset`, `--design`), stored in the file.
pub(crate) fn daemon_toml(preset: &str, design: Option<Design>) -> String {
    let mut s = format!("preset = {preset:?}\n");
    if let Some(d) = design {
        s.push_str(&format!("design = \"{d}\"\n"));
    }
    s
}

/// Starts recording `names` (unless `--no-record` without `--live`); returns once it is
/// subscribed, so nothing the stack publishes afterwards is missed.
pub(crate) fn start(
    args: &DemoRecordArgs,
    names: &ServiceNames,
    out: &Path,
    daemon_config: String,
) -> Result<Option<DemoRecorder>> {
    if args.no_record && !args.live {
        return Ok(None);
    }
    let dir = (!args.no_record).then(|| out.join("recording"));
    if let Some(d) = &dir {
        std::fs::remove_dir_all(d).ok(); // the previous demo's recording, if any
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let live = args.live.then(|| LiveOptions { host: args.live_bind.clone(), port: args.live_port });
    let cfg = ValidRecordConfig::in_process(names.clone(), dir, live, Some(daemon_config));
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = std::sync::mpsc::channel();
    let thread = {
        let stop = Arc::clone(&stop);
        std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || {
                let mut started = |s: Started| {
                    // The demo waits for this; a demo that gave up waiting is fine.
                    tx.send(s).ok();
                };
                lightseek_record::record(&cfg, &|| stop.load(Ordering::Relaxed), &mut || {}, &mut started)
                    .map_err(|e| e.to_string())
            })
            .context("starting the recorder thread")?
    };
    match rx.recv_timeout(Duration::from_secs(20)) {
        Ok(started) => {
            if let Some(f) = &started.file {
                println!("  recording: {}", f.display());
            }
            if let Some(port) = started.live_port {
                println!(
                    "  live view: ws://{}:{port} (Foxglove: Open connection, Foxglove WebSocket; layout \
                     deploy/foxglove/lightseek-layout.json)",
                    args.live_bind
                );
            }
            Ok(Some(DemoRecorder { stop, thread, started }))
        }
        Err(_) => {
            stop.store(true, Ordering::Relaxed);
            let why = match thread.join() {
                Ok(Err(e)) => e,
                _ => "it did not start within 20 s".into(),
            };
            Err(anyhow!("the demo's recorder: {why} (--no-record runs without it)"))
        }
    }
}

impl DemoRecorder {
    /// Stops the recorder (closing its file) and says where the recording is.
    pub(crate) fn finish(self) -> Result<Option<PathBuf>> {
        self.stop.store(true, Ordering::Relaxed);
        let counts =
            self.thread.join().map_err(|_| anyhow!("the recorder thread panicked"))?.map_err(|e| anyhow!(e))?;
        if let Some(f) = &self.started.file {
            let lost = [
                ("light", counts.light.lost),
                ("wheel_cmd", counts.wheel_cmd.lost),
                ("wheel_state", counts.wheel_state.lost),
                ("telemetry", counts.telemetry.lost),
                ("ground_truth", counts.ground_truth.lost),
            ];
            let lost: Vec<String> = lost.iter().filter(|(_, n)| *n > 0).map(|(t, n)| format!("{t} {n}")).collect();
            println!(
                "recording: {} ({} telemetry, {} commands, {} light samples; lost: {}); replay it: lightseek \
                 replay FILE; plot it: lightseek-lab plot FILE",
                f.display(),
                counts.telemetry.recorded,
                counts.wheel_cmd.recorded,
                counts.light.recorded,
                if lost.is_empty() { "none".to_owned() } else { lost.join(", ") },
            );
        }
        Ok(self.started.file)
    }
}
