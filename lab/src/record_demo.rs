//! `lightseek-lab demo` records by default: the recorder's loop in a thread of the demo, on the
//! demo's bus prefix, into `<out>/recording/`, started before the stack so the file begins
//! with the daemon's first tick (what replay needs); `--live` also serves the Foxglove view.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use lightseek_bus::ServiceNames;
use lightseek_core::Design;
use lightseek_record::{InProcess, LiveOptions, ValidRecordConfig};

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
pub(crate) struct DemoRecorder(InProcess);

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
    let rec = InProcess::start(cfg, Duration::from_secs(20))
        .map_err(|e| anyhow!("the demo's recorder: {e} (--no-record runs without it)"))?;
    if let Some(f) = &rec.started.file {
        println!("  recording: {}", f.display());
    }
    if let Some(port) = rec.started.live_port {
        println!(
            "  live view: ws://{}:{port} (Foxglove: Open connection, Foxglove WebSocket; layout \
             deploy/foxglove/lightseek-layout.json)",
            args.live_bind
        );
    }
    Ok(Some(DemoRecorder(rec)))
}

impl DemoRecorder {
    /// Stops the recorder (closing its file) and says where the recording is.
    pub(crate) fn finish(self) -> Result<Option<PathBuf>> {
        let DemoRecorder(rec) = self;
        let file = rec.started.file.clone();
        let counts = rec.finish()?;
        if let Some(f) = &file {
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
        Ok(file)
    }
}
