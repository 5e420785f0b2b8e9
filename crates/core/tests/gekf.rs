//! The GEKF's gradient estimate against the truth, the seed-literal variant, and the guard.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::{ControllerParams, Design, Esc, Measurement, MeasurementModel, UpdateOutcome};
use lightseek_core::{DitherGains, Gekf};

const PERIOD_S: f64 = std::f64::consts::TAU / 30.0;

/// Runs the seed-sim controller (classic design, so the dither stays large) on the point
/// robot and returns, per dither period between `from_s` and `to_s`, the period-averaged
/// estimated and true gradients.
fn period_averages(model: MeasurementModel, from_s: f64, to_s: f64) -> Vec<([f64; 2], [f64; 2])> {
    let mut p = ControllerParams::seed_sim();
    p.esc.design = Design::Classic;
    p.gekf.model = model;
    let mut esc = Esc::new(p).unwrap();
    let (mut x, mut y) = (2.0_f64, 2.0_f64);
    let dt = 0.001;
    let mut out = Vec::new();
    let (mut est, mut tru, mut n, mut start) = ([0.0; 2], [0.0; 2], 0.0, from_s);
    for i in 0..((to_s / dt) as usize) {
        let t = i as f64 * dt;
        let f = 10.0 - 0.5 * (x - 1.0).powi(2) - 1.5 * (y - 1.0).powi(2);
        let m = (i % 10 == 0).then_some(Measurement { t_s: t, value: f });
        let o = esc.step(t, m);
        if t >= from_s {
            est[0] += o.grad_hat[0];
            est[1] += o.grad_hat[1];
            tru[0] += -(x - 1.0);
            tru[1] += -3.0 * (y - 1.0);
            n += 1.0;
            if t - start >= PERIOD_S {
                out.push(([est[0] / n, est[1] / n], [tru[0] / n, tru[1] / n]));
                (est, tru, n, start) = ([0.0; 2], [0.0; 2], 0.0, t);
            }
        }
        x += o.ux_mps * dt;
        y += o.uy_mps * dt;
    }
    out
}

fn relative_error(est: [f64; 2], tru: [f64; 2]) -> f64 {
    (est[0] - tru[0]).hypot(est[1] - tru[1]) / tru[0].hypot(tru[1])
}

#[test]
fn consistent_model_tracks_the_true_gradient_within_10_percent() {
    // From 3 s (after the filter converged) to 20 s, where |grad f| falls from ~1.3 to ~0.1.
    let periods = period_averages(MeasurementModel::Consistent, 3.0, 20.0);
    assert!(periods.len() > 70);
    for (est, tru) in &periods {
        let e = relative_error(*est, *tru);
        assert!(e < 0.10, "estimate {est:?} vs true {tru:?}: {:.1} % off", 100.0 * e);
    }
}

#[test]
fn seed_literal_model_is_badly_off() {
    let periods = period_averages(MeasurementModel::SeedLiteral, 3.0, 20.0);
    let mean: f64 = periods.iter().map(|(e, t)| relative_error(*e, *t)).sum::<f64>() / periods.len() as f64;
    assert!(mean > 0.5, "the literal model should be far off, mean error {:.1} %", 100.0 * mean);
}

fn gains() -> DitherGains {
    DitherGains { c_fx: 0.3, c_fy: 0.3, a_x: 1.0, a_y: 1.0 }
}

#[test]
fn non_finite_measurement_resets_and_state_stays_finite() {
    let p = ControllerParams::seed_sim().gekf;
    let mut g = Gekf::new(p, 30.0, 0.3);
    assert_eq!(g.update(0.0, 8.0, gains()), UpdateOutcome::Anchored);
    assert_eq!(g.update(0.01, 8.1, gains()), UpdateOutcome::Updated);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(g.update(0.02, bad, gains()), UpdateOutcome::Reset);
        assert!(g.state().iter().all(|v| v.is_finite()));
        assert_eq!(g.gradient(), [0.0, 0.0]);
    }
    assert_eq!(g.resets(), 3);
    let nan_gains = DitherGains { c_fx: f64::NAN, ..gains() };
    assert_eq!(g.update(0.03, 8.0, nan_gains), UpdateOutcome::Reset);
    assert_eq!(g.resets(), 4);
}

#[test]
fn repeated_samples_and_gaps_do_not_update() {
    let p = ControllerParams::seed_sim().gekf;
    let mut g = Gekf::new(p, 30.0, 0.3);
    g.update(0.0, 8.0, gains());
    assert_eq!(g.update(0.0, 8.0, gains()), UpdateOutcome::Ignored);
    assert_eq!(g.update(-0.01, 8.0, gains()), UpdateOutcome::Ignored);
    // 0.25 x the 0.209 s period is the longest interval allowed.
    assert_eq!(g.update(0.1, 8.0, gains()), UpdateOutcome::Gap);
    assert_eq!(g.update(0.11, 8.0, gains()), UpdateOutcome::Updated);
}

#[test]
fn covariance_blow_up_resets() {
    let mut p = ControllerParams::seed_sim().gekf;
    p.p_max = 4.5;
    p.q = 100.0;
    let mut g = Gekf::new(p, 30.0, 0.3);
    g.update(0.0, 8.0, gains());
    assert_eq!(g.update(0.01, 8.0, gains()), UpdateOutcome::Reset);
    assert_eq!(g.resets(), 1);
}

#[test]
fn covariance_stays_symmetric() {
    let p = ControllerParams::seed_sim().gekf;
    let mut g = Gekf::new(p, 30.0, 0.3);
    for i in 0..500 {
        let t = i as f64 * 0.01;
        g.update(t, 8.0 + (3.0 * t).sin(), DitherGains { c_fx: 0.3 * (7.0 * t).cos(), ..gains() });
    }
    let pm = g.covariance();
    assert_eq!(*pm, pm.transpose());
}
