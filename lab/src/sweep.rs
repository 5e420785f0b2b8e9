//! `lightseek-lab sweep`.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use lightseek_core::Design;
use lightseek_sim::Preset;
use lightseek_sim::sweep::{Grid, Outcome, Scenarios, sweep};

use crate::stack_choice::StackArgs;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Base preset (name or TOML path); unswept parameters keep its values.
    #[arg(long, default_value = "tb3")]
    preset: String,
    /// Designs to sweep (each gets its own ranking).
    #[arg(long, value_delimiter = ',', default_value = "gekf")]
    design: Vec<Design>,
    /// Dither frequencies w to try [rad/s].
    #[arg(long, value_delimiter = ',')]
    omega: Vec<f64>,
    /// Gains c to try.
    #[arg(long, value_delimiter = ',')]
    c: Vec<f64>,
    /// Initial amplitudes a(0) to try.
    #[arg(long, value_delimiter = ',')]
    a0: Vec<f64>,
    /// Adaptation rates lambda to try [1/s].
    #[arg(long, value_delimiter = ',')]
    lambda: Vec<f64>,
    /// J gains alpha to try.
    #[arg(long, value_delimiter = ',')]
    alpha: Vec<f64>,
    /// High-pass corner frequencies h to try [rad/s].
    #[arg(long, value_delimiter = ',')]
    hpf: Vec<f64>,
    /// Sensor offsets ahead of the axle to try [m] (TB3 plant).
    #[arg(long, value_delimiter = ',')]
    offset: Vec<f64>,
    /// Reject runs whose demand exceeds the robot's limits by more than this factor
    /// (1 = saturation is never needed).
    #[arg(long, default_value_t = 1.0)]
    max_demand_ratio: f64,
    /// Start headings per candidate, evenly spaced.
    #[arg(long, default_value_t = 5)]
    headings: usize,
    /// Noise seeds per candidate.
    #[arg(long, default_value_t = 3)]
    seeds: usize,
    /// Simulated seconds per run; default: the preset's.
    #[arg(long)]
    duration: Option<f64>,
    /// How many of the best candidates to print.
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Directory for sweep_<design>.csv and best_<design>.toml.
    #[arg(long, default_value = "out/sweep")]
    out: PathBuf,
    #[command(flatten)]
    stack: StackArgs,
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "never".to_owned(), |t| format!("{t:.1}"))
}

fn write_csv(path: &PathBuf, outcomes: &[Outcome]) -> Result<()> {
    let mut f =
        std::io::BufWriter::new(std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?);
    writeln!(
        f,
        "omega_radps,c,a0,lambda_per_s,alpha,hpf_h_radps,sensor_offset_m,runs,converged,worst_converge_s,median_converge_s,worst_residual_ptp_m,median_residual_ptp_m,worst_final_distance_m,peak_demand_ratio,exceeds_limits"
    )?;
    for o in outcomes {
        let c = &o.candidate;
        writeln!(
            f,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.omega_radps,
            c.c,
            c.a0,
            c.lambda_per_s,
            c.alpha,
            c.hpf_h_radps,
            c.sensor_offset_m,
            o.runs,
            o.converged,
            o.worst_converge_s.map_or(String::new(), |t| t.to_string()),
            o.median_converge_s.map_or(String::new(), |t| t.to_string()),
            o.worst_residual_ptp_m,
            o.median_residual_ptp_m,
            o.worst_final_distance_m,
            o.peak_demand_ratio,
            o.exceeds_limits
        )?;
    }
    f.flush()?;
    Ok(())
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let base = Preset::load(&args.preset)?;
    let grid = Grid {
        omega_radps: args.omega.clone(),
        c: args.c.clone(),
        a0: args.a0.clone(),
        lambda_per_s: args.lambda.clone(),
        alpha: args.alpha.clone(),
        hpf_h_radps: args.hpf.clone(),
        sensor_offset_m: args.offset.clone(),
    };
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let runner = args.stack.runner(&base);
    for &design in &args.design {
        let mut sc = Scenarios::even(args.headings, args.seeds, design);
        sc.duration_s = args.duration;
        sc.max_demand_ratio = args.max_demand_ratio;
        let n = grid.candidates(&base).len();
        let start = Instant::now();
        let outcomes = sweep(runner.as_ref(), &base, &grid, &sc)?;
        println!(
            "{design}: {} valid of {n} combinations x {} runs in {:.1} s; best first (worst/median settle time, worst/median residual p-p, peak demand / limit):",
            outcomes.len(),
            sc.headings_rad.len() * sc.seeds.len(),
            start.elapsed().as_secs_f64()
        );
        for o in outcomes.iter().take(args.top) {
            let c = &o.candidate;
            println!(
                "  w={:<5} c={:<5} a0={:<6} lam={:<6} alpha={:<6} h={:<5} d={:<5} | {}/{} settled, worst {} s, median {} s | p-p {:.3}/{:.3} m | final <= {:.3} m | demand {:.0} %{}",
                c.omega_radps,
                c.c,
                c.a0,
                c.lambda_per_s,
                c.alpha,
                c.hpf_h_radps,
                c.sensor_offset_m,
                o.converged,
                o.runs,
                fmt_opt(o.worst_converge_s),
                fmt_opt(o.median_converge_s),
                o.worst_residual_ptp_m,
                o.median_residual_ptp_m,
                o.worst_final_distance_m,
                100.0 * o.peak_demand_ratio,
                if o.exceeds_limits { " REJECTED (exceeds limits)" } else { "" }
            );
        }
        write_csv(&args.out.join(format!("sweep_{design}.csv")), &outcomes)?;
        if let Some(best) = outcomes.first().filter(|o| !o.exceeds_limits && o.worst_converge_s.is_some()) {
            let mut p = best.candidate.apply(&base);
            p.controller.esc.design = design;
            let path = args.out.join(format!("best_{design}.toml"));
            std::fs::write(&path, p.to_toml()?).with_context(|| format!("writing {}", path.display()))?;
            println!("  best written to {}", path.display());
        }
    }
    Ok(())
}
