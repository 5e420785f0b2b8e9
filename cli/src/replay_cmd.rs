//! `lightseek replay FILE.mcap [--preset P | --design D | --config lightseekd.toml]`: the
//! bit-identity check of a recording, or (with another controller) the open-loop comparison.

use std::path::PathBuf;

use anyhow::{Result, bail};
use lightseek::replay;
use lightseek_core::Design;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// The recording (`lightseek record`'s or `lightseek-lab demo`'s .mcap).
    file: PathBuf,
    /// Another controller preset: re-run the recorded inputs under it (open loop).
    #[arg(long)]
    preset: Option<String>,
    /// Another controller design: re-run the recorded inputs under it (open loop).
    #[arg(long)]
    design: Option<Design>,
    /// A lightseekd.toml to run instead of the one the recording stored (open loop).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Where the open-loop comparison goes (CSV); default `<file>.replay.csv` beside it.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let rec = lightseek_record::open(&args.file)?;
    if let Some(t) = &rec.truncated {
        eprintln!("note: {}: {t}", args.file.display());
    }
    let replay::Ticks { ticks, cut } = replay::ticks(&rec)?;
    if cut > 0 {
        eprintln!("note: {}: the last {cut} ticks' inputs are past its torn end; not replayed", args.file.display());
    }
    let other = args.preset.is_some() || args.design.is_some() || args.config.is_some();
    let cfg = replay::daemon_config(&rec, args.config.as_deref(), args.preset.as_deref(), args.design)?;
    if other {
        let rows = replay::open_loop(&ticks, &cfg);
        let out = args.out.clone().unwrap_or_else(|| replay::default_comparison_path(&args.file));
        replay::write_comparison(&out, &rows)?;
        let moved = |f: &dyn Fn(&replay::CompareRow) -> f64| rows.iter().map(f).map(f64::abs).sum::<f64>();
        let controller = format!("{}{}", cfg.source(), args.design.map_or(String::new(), |d| format!(", design {d}")));
        println!(
            "OPEN LOOP: the recorded light samples and wheel states of {} ticks through controller {} (the recording \
             ran {}). The robot did not move as this controller commanded, so later samples are still the recorded \
             run's: this compares commands on the same inputs, not outcomes.",
            rows.len(),
            controller,
            rec.daemon_config().map_or("an unrecorded controller".to_owned(), |c| c.trim().replace('\n', "; ")),
        );
        println!(
            "  mean |linear| recorded {:.4} m/s, replayed {:.4} m/s; final a recorded ({:.4}, {:.4}), replayed ({:.4}, {:.4})",
            moved(&|r| r.recorded_cmd.linear_mps) / rows.len().max(1) as f64,
            moved(&|r| r.replayed_cmd.linear_mps) / rows.len().max(1) as f64,
            rows.last().map_or(0.0, |r| r.recorded.a_x),
            rows.last().map_or(0.0, |r| r.recorded.a_y),
            rows.last().map_or(0.0, |r| r.replayed.a_x),
            rows.last().map_or(0.0, |r| r.replayed.a_y),
        );
        println!("  comparison: {}", out.display());
        return Ok(());
    }
    let check = replay::check(&ticks, &cfg);
    match &check.divergence {
        None => {
            println!(
                "replay {}: {} ticks through DaemonLoop::step ({}): every recorded command ({} checked, {} not \
                 recorded) and telemetry value reproduced bit for bit",
                args.file.display(),
                check.ticks,
                cfg.source(),
                check.commands_checked,
                check.commands_missing
            );
            Ok(())
        }
        Some(d) => bail!(
            "replay {}: first divergence at tick {} (t = {:.3} s): {} recorded {}, replayed {} ({} ticks identical before it)",
            args.file.display(),
            d.tick,
            d.t_s,
            d.field,
            d.recorded,
            d.replayed,
            check.ticks - 1
        ),
    }
}
