//! `lightseek-lab simulate`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use lightseek_core::Design;
use lightseek_sim::plot::{self, Series};
use lightseek_sim::{Preset, RunOptions};

use crate::stack_choice::StackArgs;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Built-in preset name (seed-sim, seed-exp1, seed-light, seed-moving, tb3, tb3-moving) or a TOML path.
    #[arg(long, default_value = "seed-sim")]
    preset: String,
    /// Controller design; default: the preset's.
    #[arg(long)]
    design: Option<Design>,
    /// Simulated seconds; default: the preset's.
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory for trace.csv, summary.json and the plots.
    #[arg(long, default_value = "out/simulate")]
    out: PathBuf,
    /// Run classic and GEKF and overlay them in each figure.
    #[arg(long)]
    compare: bool,
    /// Exponent p of the 1/t^p bound drawn under |J| (Theorem 1 wants p > 1).
    #[arg(long, default_value_t = 1.1)]
    bound_p: f64,
    /// Skip the PNG figures.
    #[arg(long)]
    no_plots: bool,
    #[command(flatten)]
    stack: StackArgs,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let preset = Preset::load(&args.preset)?;
    let designs: Vec<Option<Design>> =
        if args.compare { vec![Some(Design::Classic), Some(Design::Gekf)] } else { vec![args.design] };
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let runner = args.stack.runner(&preset);
    let mut results = Vec::new();
    for design in designs {
        let start = Instant::now();
        let opts = RunOptions { design, duration_s: args.duration, ..RunOptions::default() };
        let r = runner.run_with(&preset, &opts, &mut |_| {})?;
        let wall_s = start.elapsed().as_secs_f64();
        println!(
            "{} (simulated {:.0} s in {:.3} s, {})",
            r.summary.human(),
            r.summary.duration_s,
            wall_s,
            runner.name()
        );
        results.push(r);
    }
    let single = results.len() == 1;
    for r in &results {
        let suffix = if single { String::new() } else { format!("_{}", r.design) };
        let csv = args.out.join(format!("trace{suffix}.csv"));
        let file = std::fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?;
        r.trace.write_csv(std::io::BufWriter::new(file)).with_context(|| format!("writing {}", csv.display()))?;
    }
    let summaries: Vec<_> = results.iter().map(|r| &r.summary).collect();
    let json =
        if single { serde_json::to_string_pretty(&summaries[0])? } else { serde_json::to_string_pretty(&summaries)? };
    let path = args.out.join("summary.json");
    std::fs::write(&path, json + "\n").with_context(|| format!("writing {}", path.display()))?;
    if !args.no_plots {
        let series: Vec<Series<'_>> =
            results.iter().map(|r| Series { label: r.design.to_string(), trace: &r.trace }).collect();
        let files = plot::write_all(&args.out, &series, args.bound_p)?;
        println!("wrote {} figures, trace and summary.json to {}", files.len(), args.out.display());
    }
    Ok(())
}
