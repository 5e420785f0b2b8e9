//! The seed's phase-1 simulation and the moving source, reproduced on the point robot.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::Design;
use lightseek_sim::metrics::{peak_to_peak, settle_time};
use lightseek_sim::{Preset, RunOptions, run};

fn simulate(preset: &str, design: Design) -> lightseek_sim::RunResult {
    let p = Preset::load(preset).unwrap();
    run(&p, &RunOptions { design: Some(design), record_every: 1, ..RunOptions::default() }).unwrap()
}

#[test]
fn seed_sim_gekf_converges_with_attenuated_oscillation() {
    let r = simulate("seed-sim", Design::Gekf);
    let s = &r.summary;
    let t = s.converge_time_s.expect("GEKF design must settle within 0.1 of (1,1)");
    assert!(t < 80.0, "settled only at {t:.1} s");
    assert!(t > 30.0, "settled implausibly early at {t:.1} s");
    assert!(s.residual_ptp_m[0] < 0.05 && s.residual_ptp_m[1] < 0.05, "residual p-p {:?}", s.residual_ptp_m);
    // The amplitudes decayed (independent re-implementation: a -> (0.06, 0.004) at 200 s).
    assert!(s.final_amplitude[0] < 0.1 && s.final_amplitude[1] < 0.02, "{:?}", s.final_amplitude);
    assert!(s.final_distance_m < 0.05);
}

#[test]
fn seed_sim_classic_keeps_oscillating() {
    let r = simulate("seed-sim", Design::Classic);
    let s = &r.summary;
    assert_eq!(s.converge_time_s, None, "classic design must never stay within 0.1");
    assert!(s.residual_ptp_m[0] > 0.2 && s.residual_ptp_m[1] > 0.2, "residual p-p {:?}", s.residual_ptp_m);
    assert_eq!(s.final_amplitude, [1.0, 1.0]);
}

#[test]
fn seed_sim_classic_without_hpf_oscillates_more() {
    let mut p = Preset::load("seed-sim").unwrap();
    p.controller.esc.hpf.enabled = false;
    let r = run(&p, &RunOptions { design: Some(Design::Classic), ..RunOptions::default() }).unwrap();
    // c f* keeps a large dither: ~1.1 peak-to-peak without the HPF against ~0.37 with it.
    assert!(r.summary.residual_ptp_m[0] > 0.8, "{:?}", r.summary.residual_ptp_m);
}

#[test]
fn moving_source_regrows_amplitude_and_reconverges() {
    let r = simulate("seed-moving", Design::Gekf);
    let rows = &r.trace.rows;
    let at = |t: f64| rows[rows.partition_point(|row| row.t < t)];
    let before = at(119.0);
    assert!(before.distance() < 0.1, "should sit at the first source before the jump");
    // After the jump the gradient is large again: J > a, so the amplitude grows.
    let peak_after = rows.iter().filter(|r| r.t > 120.0 && r.t < 160.0).map(|r| r.a_x.max(r.a_y)).fold(0.0, f64::max);
    assert!(
        peak_after > 2.0 * before.a_x.max(before.a_y),
        "amplitude should grow after the jump: before {:.4}, peak after {peak_after:.4}",
        before.a_x.max(before.a_y)
    );
    let after_jump: Vec<_> = rows.iter().copied().filter(|r| r.t >= 120.0).collect();
    let t = settle_time(&after_jump, 0.1).expect("must re-converge to the moved source");
    assert!(t < 250.0, "re-converged only at {t:.1} s");
    assert!(peak_to_peak(r.trace.since(290.0)).iter().all(|p| *p < 0.05));
}

#[test]
fn other_seed_presets_load_and_run_finite() {
    for name in ["seed-exp1", "seed-light", "tb3", "tb3-moving"] {
        let p = Preset::load(name).unwrap();
        let r = run(&p, &RunOptions { duration_s: Some(20.0), ..RunOptions::default() }).unwrap();
        assert!(r.trace.rows.iter().all(|row| row.values().iter().all(|v| v.is_finite())), "{name}");
    }
}
