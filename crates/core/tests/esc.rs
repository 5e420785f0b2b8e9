//! The controller's closed-loop behaviour on a point robot.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::{ControllerParams, Design, Esc, Measurement};

fn quadratic(x: f64, y: f64) -> f64 {
    10.0 - 0.5 * (x - 1.0).powi(2) - 1.5 * (y - 1.0).powi(2)
}

/// Runs the point robot for `t_end` seconds and returns the final position.
fn run_from(design: Design, start: (f64, f64), t_end: f64) -> (f64, f64) {
    let mut p = ControllerParams::seed_sim();
    p.esc.design = design;
    let mut esc = Esc::new(p).unwrap();
    let (mut x, mut y) = start;
    let dt = 0.001;
    for i in 0..((t_end / dt) as usize) {
        let t = i as f64 * dt;
        let m = (i % 10 == 0).then_some(Measurement { t_s: t, value: quadratic(x, y) });
        let o = esc.step(t, m);
        x += o.ux_mps * dt;
        y += o.uy_mps * dt;
    }
    (x, y)
}

#[test]
fn mean_motion_ascends_from_several_starts() {
    // Averaged over whole dither periods the motion follows the Lie bracket direction
    // (c/2)[[a_x, -cF], [cF, a_y]] grad f, which has a positive component along grad f.
    let period = std::f64::consts::TAU / 30.0;
    for start in [(2.0, 2.0), (-1.0, 0.5), (3.0, -1.0), (0.0, 3.0), (-0.5, 2.5)] {
        let f0 = quadratic(start.0, start.1);
        let (x, y) = run_from(Design::Classic, start, 10.0 * period);
        let f1 = quadratic(x, y);
        assert!(f1 > f0, "from {start:?}: f went {f0:.3} -> {f1:.3}");
        let g = (-(start.0 - 1.0), -3.0 * (start.1 - 1.0));
        let along = (x - start.0) * g.0 + (y - start.1) * g.1;
        assert!(along > 0.0, "from {start:?}: moved against the gradient");
    }
}

#[test]
fn classic_keeps_amplitudes_and_gekf_attenuates() {
    let mut p = ControllerParams::seed_sim();
    p.esc.design = Design::Classic;
    let mut classic = Esc::new(p).unwrap();
    p.esc.design = Design::Gekf;
    let mut gekf = Esc::new(p).unwrap();
    let (mut xc, mut yc, mut xg, mut yg) = (2.0, 2.0, 2.0, 2.0);
    for i in 0..100_000 {
        let t = i as f64 * 0.001;
        let m = |x, y| (i % 10 == 0).then_some(Measurement { t_s: t, value: quadratic(x, y) });
        let oc = classic.step(t, m(xc, yc));
        let og = gekf.step(t, m(xg, yg));
        xc += oc.ux_mps * 0.001;
        yc += oc.uy_mps * 0.001;
        xg += og.ux_mps * 0.001;
        yg += og.uy_mps * 0.001;
    }
    assert_eq!(classic.amplitudes(), [1.0, 1.0]);
    let a = gekf.amplitudes();
    assert!(a[0] < 0.35 && a[1] < 0.05, "GEKF amplitudes should have decayed: {a:?}");
}

#[test]
fn non_finite_inputs_stop_and_reset_but_outputs_stay_finite() {
    let mut esc = Esc::new(ControllerParams::seed_sim()).unwrap();
    for i in 0..100 {
        let t = i as f64 * 0.001;
        let o = esc.step(t, (i % 10 == 0).then_some(Measurement { t_s: t, value: 8.0 }));
        assert!(!o.flags.fault);
    }
    let before = esc.counters();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let o = esc.step(0.1, Some(Measurement { t_s: 0.1, value: bad }));
        assert!(o.flags.fault);
        assert_eq!((o.ux_mps, o.uy_mps), (0.0, 0.0));
        assert!(o.a.iter().chain(&o.grad_hat).chain(&o.j).all(|v| v.is_finite()));
    }
    let o = esc.step(f64::NAN, None);
    assert!(o.flags.fault && o.ux_mps == 0.0);
    let o = esc.step(0.11, Some(Measurement { t_s: f64::INFINITY, value: 8.0 }));
    assert!(o.flags.fault);
    let after = esc.counters();
    assert_eq!(after.rejected_inputs - before.rejected_inputs, 4);
    assert_eq!(after.filter_resets - before.filter_resets, 5);
    // Good input again: no fault, finite motion.
    let mut last = None;
    for i in 0..50 {
        let t = 0.2 + i as f64 * 0.001;
        last = Some(esc.step(t, (i % 10 == 0).then_some(Measurement { t_s: t, value: 8.0 })));
    }
    let o = last.unwrap();
    assert!(!o.flags.fault && o.ux_mps.is_finite() && o.ux_mps != 0.0);
}

#[test]
fn no_output_before_the_first_measurement() {
    let mut esc = Esc::new(ControllerParams::seed_sim()).unwrap();
    let o = esc.step(0.0, None);
    assert_eq!((o.ux_mps, o.uy_mps), (0.0, 0.0));
    assert!(!o.flags.fault);
}
