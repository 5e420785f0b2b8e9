//! Cost of one control tick (ESC + GEKF update), the daemon's hot path.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lightseek_core::{ControllerParams, Esc, Measurement};

fn tick(c: &mut Criterion) {
    let params = ControllerParams::seed_sim();
    let mut esc = Esc::new(params).unwrap();
    let mut t = 0.0;
    let mut x = 2.0_f64;
    // Warm up so the filters are in their running state.
    for _ in 0..1000 {
        let o = esc.step(t, Some(Measurement { t_s: t, value: 10.0 - 0.5 * (x - 1.0).powi(2) }));
        x += o.ux_mps * 1e-3;
        t += 0.01;
    }
    c.bench_function("tick_with_gekf_update", |b| {
        b.iter(|| {
            t += 0.01;
            let o = esc.step(black_box(t), Some(Measurement { t_s: t, value: black_box(9.5) }));
            black_box(o)
        })
    });
    c.bench_function("tick_without_sample", |b| {
        b.iter(|| {
            t += 0.001;
            black_box(esc.step(black_box(t), None))
        })
    });
}

criterion_group!(benches, tick);
criterion_main!(benches);
