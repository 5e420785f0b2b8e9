//! High-pass initial states and the exact discretisation.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::HpfInit;
use lightseek_core::filters::{HighPass, LowPass};

#[test]
fn zero_state_passes_the_first_value_and_steady_state_starts_at_zero() {
    let mut zero = HighPass::new(1.0, HpfInit::Zero, 0.001);
    let mut steady = HighPass::new(1.0, HpfInit::SteadyState, 0.001);
    assert_eq!(zero.output(10.0), 10.0);
    assert_eq!(steady.output(10.0), 0.0);
    let z1 = zero.step(10.0);
    assert!((z1 - 10.0 * (-0.001_f64).exp()).abs() < 1e-12);
    assert_eq!(steady.step(10.0), 0.0);
}

#[test]
fn step_response_decays_as_exp_minus_h_t() {
    // A held input: after 1/h seconds the output is e^-1 of the step, whatever the step size.
    for dt in [0.001, 0.01, 0.1] {
        let mut hp = HighPass::new(2.0, HpfInit::Zero, dt);
        let mut out = 0.0;
        for _ in 0..((0.5 / dt).round() as usize) {
            out = hp.step(4.0);
        }
        assert!((out - 4.0 * (-1.0_f64).exp()).abs() < 1e-9, "dt {dt}: {out}");
    }
}

#[test]
fn reset_reinitialises_from_the_next_input() {
    let mut hp = HighPass::new(1.0, HpfInit::SteadyState, 0.01);
    hp.step(5.0);
    hp.step(6.0);
    hp.reset();
    assert_eq!(hp.step(100.0), 0.0);
}

#[test]
fn low_pass_tracks_and_zero_tau_passes_through() {
    let mut lp = LowPass::new(1.0);
    assert_eq!(lp.step(3.0, 0.1), 3.0);
    let y = lp.step(0.0, 1.0);
    assert!((y - 3.0 * (-1.0_f64).exp()).abs() < 1e-12);
    let mut off = LowPass::new(0.0);
    assert_eq!(off.step(7.0, 0.1), 7.0);
    assert_eq!(off.step(-2.0, 0.1), -2.0);
}
