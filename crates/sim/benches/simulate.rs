//! A whole 200 s simulation at 1 kHz (seed-sim and tb3): the offline simulator's speed.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lightseek_sim::{Preset, RunOptions, run};

fn simulate(c: &mut Criterion) {
    let mut g = c.benchmark_group("simulate_200s_1khz");
    g.sample_size(20);
    for name in ["seed-sim", "tb3"] {
        let p = Preset::load(name).unwrap();
        let opts = RunOptions { duration_s: Some(200.0), ..RunOptions::default() };
        g.bench_function(name, |b| b.iter(|| black_box(run(&p, &opts).unwrap().summary.final_distance_m)));
    }
    g.finish();
}

criterion_group!(benches, simulate);
criterion_main!(benches);
