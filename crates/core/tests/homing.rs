//! The displacement model in the state's units, and the homing design's finish.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::homing::{Finish, FinishEvent};
use lightseek_core::stall::Stall;
use lightseek_core::{
    ControllerParams, DitherGains, Gekf, HomingParams, MeasurementModel, Observation, StateNoise, UpdateOutcome,
};

fn state_noise() -> StateNoise {
    StateNoise {
        p0_grad: 4.0,
        p0_rate: 1e-6,
        p0_f: 1e-2,
        q_grad_per_s: 1e-5,
        q_grad_per_m: 0.3,
        q_grad_ref: 0.0,
        q_rate_per_s: 0.0,
        q_f_per_s: 1e-6,
        noise_rel: 0.0,
        noise_abs: 0.0,
    }
}

/// The commanded dither says nothing (all gains zero, as when the command saturates to a
/// standstill or an approach term the model does not know moves the robot): only the measured
/// displacement can tell the gradient.
#[test]
fn displacement_model_recovers_a_linear_field_from_measured_motion_alone() {
    let mut p = ControllerParams::seed_sim().gekf;
    p.model = MeasurementModel::Displacement;
    p.r = 1e-6;
    p.state_noise = Some(state_noise());
    let mut g = Gekf::new(p, 3.0, 0.5);
    let zero = DitherGains { c_fx: 0.0, c_fy: 0.0, a_x: 0.0, a_y: 0.0 };
    let grad = [0.3, -0.2];
    for i in 0..500 {
        let t = f64::from(i) * 0.02;
        // A drive along x with a circular wiggle of 3 cm.
        let point = [0.1 * t + 0.03 * (3.0 * t).cos(), 0.03 * (3.0 * t).sin()];
        let y = 5.0 + grad[0] * point[0] + grad[1] * point[1];
        let out = g.observe(Observation { t_s: t, y, gains: zero, point: Some(point), extra_var: 0.0 });
        assert_ne!(out, UpdateOutcome::Reset);
    }
    let est = g.gradient();
    assert!((est[0] - grad[0]).abs() < 0.01 && (est[1] - grad[1]).abs() < 0.01, "{est:?}");
    // In the state's units the covariance is the gradient's own: far below the prior (4) once
    // observed, least across the drive (only the wiggle sees y).
    let cov = g.gradient_covariance();
    assert!(cov[0][0] < 0.01 && cov[1][1] < 0.04, "{cov:?}");
}

#[test]
fn consistent_model_cannot_see_motion_it_did_not_command() {
    // Same data through the consistent model: with zero gains the modelled displacement is
    // zero, so the estimate stays at its prior (zero), the failure the displacement model fixes.
    let mut p = ControllerParams::seed_sim().gekf;
    p.state_noise = Some(state_noise());
    let mut g = Gekf::new(p, 3.0, 0.5);
    let zero = DitherGains { c_fx: 0.0, c_fy: 0.0, a_x: 0.0, a_y: 0.0 };
    for i in 0..500 {
        let t = f64::from(i) * 0.02;
        let point = [0.1 * t, 0.0];
        g.observe(Observation { t_s: t, y: 5.0 + 0.3 * point[0], gains: zero, point: Some(point), extra_var: 0.0 });
    }
    assert_eq!(g.gradient(), [0.0, 0.0]);
}

#[test]
fn standing_still_keeps_the_estimate_and_never_diverges() {
    let mut p = ControllerParams::seed_sim().gekf;
    p.model = MeasurementModel::Displacement;
    p.state_noise = Some(StateNoise { q_grad_per_s: 1.0, q_rate_per_s: 1.0, ..state_noise() });
    let mut g = Gekf::new(p, 3.0, 0.5);
    let zero = DitherGains { c_fx: 0.0, c_fy: 0.0, a_x: 0.0, a_y: 0.0 };
    // An hour at 50 Hz without moving: P is capped at the prior instead of growing until the
    // divergence guard resets the filter.
    for i in 0..180_000 {
        let out = g.observe(Observation {
            t_s: f64::from(i) * 0.02,
            y: 5.0,
            gains: zero,
            point: Some([1.0, 2.0]),
            extra_var: 0.0,
        });
        assert_ne!(out, UpdateOutcome::Reset, "sample {i}");
    }
    let cov = g.gradient_covariance();
    assert!(cov[0][0] <= 4.0 + 1e-9 && cov[1][1] <= 4.0 + 1e-9, "{cov:?}");
    assert_eq!(g.resets(), 0);
}

/// The shipped `tb3` preset's `[controller.esc.homing]`.
fn homing() -> HomingParams {
    let table: toml::Table = toml::from_str(include_str!("../../../presets/tb3.toml")).unwrap();
    table["controller"]["esc"]["homing"].clone().try_into().unwrap()
}

#[test]
fn finish_needs_a_dead_dither_a_small_gradient_and_a_live_sensor_for_the_hold() {
    let h = homing();
    let small = [[1e-4, 0.0], [0.0, 1e-4]];
    let dead = [0.5 * h.found_amplitude; 2];
    let mut f = Finish::new(h);
    let mut t = 0.0;
    let mut value = 1000.0;
    // A live sensor: the value flickers between two 4 lx steps.
    let mut step = |f: &mut Finish, t: f64, a: [f64; 2], g: [f64; 2]| {
        value = if value == 1000.0 { 1004.0 } else { 1000.0 };
        f.on_measurement(t, value, value.ln(), 1e-4);
        f.on_tick(t, a, g, &small)
    };
    // Large dither: never found.
    while t < 5.0 {
        assert!(!step(&mut f, t, [0.08; 2], [0.0; 2]));
        t += 0.02;
    }
    // Dead dither and small gradient: found after the hold, not before.
    let start = t;
    let mut found_at = None;
    while t < start + 2.0 * h.found_hold_s + 0.1 {
        if step(&mut f, t, dead, [0.01, 0.0]) && found_at.is_none() {
            found_at = Some(t - start);
        }
        t += 0.02;
    }
    let after = found_at.unwrap();
    assert!(after >= h.found_hold_s - 0.03 && after <= h.found_hold_s + 0.1, "found {after:.2} s into the hold");
    assert!(f.is_found());
}

#[test]
fn a_frozen_value_never_finds_and_a_light_change_resumes() {
    let h = homing();
    let small = [[1e-4, 0.0], [0.0, 1e-4]];
    let dead = [0.5 * h.found_amplitude; 2];
    let mut f = Finish::new(h);
    // Bit-identical readings: everything else says found, the sensor does not.
    for i in 0..1000 {
        let t = f64::from(i) * 0.02;
        f.on_measurement(t, 300.0, 300.0_f64.ln(), 1e-4);
        assert!(!f.on_tick(t, dead, [0.0; 2], &small), "found on a frozen value at {t:.2} s");
    }
    // Live again, and found.
    let mut t = 20.0;
    let mut v = 1000.0;
    while !f.is_found() {
        v = if v == 1000.0 { 1004.0 } else { 1000.0 };
        f.on_measurement(t, v, f64::ln(v), 1e-4);
        f.on_tick(t, dead, [0.0; 2], &small);
        t += 0.02;
        assert!(t < 30.0);
    }
    // Noise around the same light does not resume...
    let until = t + 10.0;
    while t < until {
        v = if v == 1000.0 { 1004.0 } else { 1000.0 };
        assert_eq!(f.on_measurement(t, v, f64::ln(v), 1e-4), FinishEvent::None);
        t += 0.02;
    }
    // ...the lamp moving away (the light falls to a third) does, within two blocks.
    let jump = t;
    loop {
        v = if v == 330.0 { 334.0 } else { 330.0 };
        if f.on_measurement(t, v, f64::ln(v), 1e-4) == FinishEvent::Resume {
            break;
        }
        t += 0.02;
        assert!(t - jump < 2.0 * h.resume_window_s + 0.1, "no resume {:.2} s after the change", t - jump);
    }
    assert!(!f.is_found());
}

#[test]
fn the_noise_scale_starts_at_the_prior_and_measures_a_noisier_sensor_never_below_the_model() {
    use lightseek_core::homing::NoiseScale;
    let h = homing();
    assert_eq!((h.noise_prior, h.noise_prior_s, h.noise_adapt_tau_s), (3.0, 0.5, 2.0));
    // Before any sample: the prior, 3x the model's noise (9x its variance).
    let mut n = NoiseScale::new(&h);
    assert_eq!(n.scale(), 9.0);
    // A sensor as the model says: a time-weighted mean with the prior's 0.5 s, so after 0.5 s
    // of samples halfway (5), after 2 s (1 + 8 x 0.5 / 2.5) = 2.6, then forgotten over 2 s.
    for _ in 0..25 {
        n.update(1.0, 0.02, 2.0);
    }
    assert!((n.scale() - 5.0).abs() < 1e-9, "{}", n.scale());
    for _ in 0..75 {
        n.update(1.0, 0.02, 2.0);
    }
    assert!((n.scale() - 2.6).abs() < 0.05, "{}", n.scale());
    for _ in 0..500 {
        n.update(1.0, 0.02, 2.0);
    }
    assert!(n.scale() < 1.02, "{}", n.scale());
    // Noisier than the model (3x): measured.
    for _ in 0..1000 {
        n.update(9.0, 0.02, 2.0);
    }
    assert!((n.scale() - 9.0).abs() < 1e-3, "{}", n.scale());
    // A sensor quieter than the model: the model stays the floor.
    for _ in 0..2000 {
        n.update(0.25, 0.02, 2.0);
    }
    assert_eq!(n.scale(), 1.0);
    n.update(f64::NAN, 0.02, 2.0);
    assert_eq!(n.scale(), 1.0);
    // One huge difference early moves it by at most its share of the weight (0.02 of 0.52 s).
    let mut n = NoiseScale::new(&h);
    n.update(1000.0, 0.02, 2.0);
    assert!((n.scale() - (9.0 + (1000.0 - 9.0) * 0.02 / 0.52)).abs() < 1e-9);
    // Without a prior (`noise_prior_s = 0`, the rule before issue 25): the model until 25
    // differences, then their plain mean.
    let mut n = NoiseScale::new(&HomingParams { noise_prior_s: 0.0, ..h });
    assert_eq!(n.scale(), 1.0);
    for _ in 0..24 {
        n.update(9.0, 0.02, 2.0);
    }
    assert_eq!(n.scale(), 1.0);
    n.update(9.0, 0.02, 2.0);
    assert!((n.scale() - 9.0).abs() < 1e-9);
}

#[test]
fn one_ticks_bound_neither_sets_the_reference_nor_latches_near() {
    use lightseek_core::homing::Approach;
    let h = homing();
    assert_eq!(h.reference_hold_s, 1.0);
    let small = [[0.01, 0.0], [0.0, 0.01]]; // sigma 0.1
    let mut a = Approach::default();
    let dt = 0.01;
    // 3 s at a weak gradient (bound 0.3 - 0.2 = 0.1 < full_speed_grad 0.2)...
    for _ in 0..300 {
        a.update(&h, [0.3, 0.0], &small, dt);
    }
    assert!((a.reference_grad() - 0.1).abs() < 1e-9 && !a.is_near());
    // ...one tick at 2 /m (an outlier through the filter), and 0.5 s of it: neither counts.
    for k in 0..50 {
        a.update(&h, [2.0, 0.0], &small, dt);
        assert!(a.reference_grad() < 0.11 && !a.is_near(), "tick {k}: {}", a.reference_grad());
    }
    for _ in 0..300 {
        a.update(&h, [0.3, 0.0], &small, dt);
    }
    assert!(a.reference_grad() < 0.11 && !a.is_near());
    // A bound held for the hold counts, within twice the hold.
    let mut held_after = None;
    for k in 0..250 {
        a.update(&h, [1.0, 0.0], &small, dt);
        if held_after.is_none() && a.is_near() {
            held_after = Some(f64::from(k + 1) * dt);
        }
    }
    let s = held_after.unwrap();
    assert!((h.reference_hold_s..=2.0 * h.reference_hold_s + 1e-9).contains(&s), "near after {s:.2} s");
    assert!((a.reference_grad() - 0.8).abs() < 1e-2, "{}", a.reference_grad());
    // Without a hold every tick counts (the rule before issue 25).
    let mut b = Approach::default();
    b.update(&HomingParams { reference_hold_s: 0.0, ..h }, [2.0, 0.0], &small, dt);
    assert!(b.is_near() && (b.reference_grad() - 1.8).abs() < 1e-9);
}

#[test]
fn the_j0_ablation_never_uses_the_gradient() {
    use lightseek_core::{Design, Esc, Measurement, TickFlags};
    let table: toml::Table = toml::from_str(include_str!("../../../presets/tb3.toml")).unwrap();
    let mut p: ControllerParams = ControllerParams {
        esc: table["controller"]["esc"].clone().try_into().unwrap(),
        gekf: table["controller"]["gekf"].clone().try_into().unwrap(),
        ..ControllerParams::seed_sim()
    };
    p.dt_s = 0.01;
    p.sample_period_s = 0.02;
    let run = |design: Design| {
        let mut q = p;
        q.esc.design = design;
        let mut esc = Esc::new(q).unwrap();
        // A steep linear field along x, the point moving as commanded.
        let (mut x, mut y) = (0.0_f64, 0.0_f64);
        let mut approach = 0.0_f64;
        for k in 0..2000 {
            let t = k as f64 * 0.01;
            if k % 2 == 0 {
                // The displacement model gets the point's position, as from the encoders.
                let m = Measurement { t_s: t, value: 100.0 * (0.5 * x).exp() };
                esc.measure_at(m, Some([x, y])).unwrap();
            }
            let o = esc.advance(t, TickFlags::default());
            x += o.ux_mps * 0.01;
            y += o.uy_mps * 0.01;
            approach = approach.max(x);
        }
        (esc, approach, y)
    };
    let (homing, homing_x, _) = run(Design::Homing);
    let (j0, j0_x, _) = run(Design::HomingJ0);
    // The estimator runs in both; only the design ignores it.
    assert!(homing.gekf().gradient()[0] > 0.2 && j0.gekf().gradient()[0] > 0.2);
    assert!(homing_x > 1.0, "homing approached only {homing_x:.2} m");
    assert!(j0_x < 0.3 * homing_x, "the ablation moved {j0_x:.2} m along the gradient");
    // Without the gradient the dither keeps at least its initial amplitude (never near).
    assert!(j0.amplitudes()[0] >= p.esc.a0[0] - 1e-9);
}

/// Unit normal samples, reproducible without a dependency: xorshift64* and Box-Muller.
struct Gauss(u64);

impl Gauss {
    fn new(seed: u64) -> Self {
        Gauss(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    fn uniform(&mut self) -> f64 {
        let r = &mut self.0;
        *r ^= *r >> 12;
        *r ^= *r << 25;
        *r ^= *r >> 27;
        ((r.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

/// A lamp 0.5 m above the floor (peak 1000 lx, 5 % ambient) seen by a point that moves as
/// commanded within 0.22 m/s, its sensor 2 % + 10 lx noisy (twice `tb3`'s model); one reading
/// at `outlier_s` is `outlier` times the light. Returns when it entered 0.1 m for good, the
/// largest reference gradient within 3 s after the outlier, and whether near latched then.
fn lamp_run(p: ControllerParams, outlier_s: f64, outlier: f64, seed: u64) -> (Option<f64>, f64, Option<f64>) {
    use lightseek_core::{Esc, Measurement, TickFlags};
    let mut esc = Esc::new(p).unwrap();
    let mut gauss = Gauss::new(seed);
    let light = |x: f64, y: f64| 237.5 / (x * x + y * y + 0.25) + 50.0;
    let (mut x, mut y) = (2.0_f64, 0.0_f64);
    let (mut inside_since, mut ref_max, mut near_at) = (None, 0.0_f64, None);
    for k in 0..4000 {
        let t = f64::from(k) * 0.01;
        if k % 2 == 0 {
            let i = light(x, y);
            let noisy = i + (0.02 * i).hypot(10.0) * gauss.next();
            let value = if (t - outlier_s).abs() < 0.005 { outlier * i } else { noisy.max(1.0) };
            esc.measure_at(Measurement { t_s: t, value }, Some([x, y])).unwrap();
        }
        let o = esc.advance(t, TickFlags::default());
        let (ux, uy) = (o.ux_mps, o.uy_mps);
        let scale = (0.22 / ux.hypot(uy)).min(1.0);
        x += scale * ux * 0.01;
        y += scale * uy * 0.01;
        if t > outlier_s && t < outlier_s + 3.0 {
            ref_max = ref_max.max(esc.approach().reference_grad());
        }
        if esc.approach().is_near() {
            near_at.get_or_insert(t);
        }
        if x.hypot(y) < 0.1 {
            inside_since.get_or_insert(t);
        } else {
            inside_since = None;
        }
    }
    (inside_since, ref_max, near_at)
}

fn tb3_params() -> ControllerParams {
    let table: toml::Table = toml::from_str(include_str!("../../../presets/tb3.toml")).unwrap();
    ControllerParams {
        esc: table["controller"]["esc"].clone().try_into().unwrap(),
        gekf: table["controller"]["gekf"].clone().try_into().unwrap(),
        dt_s: 0.01,
        sample_period_s: 0.02,
    }
}

#[test]
fn one_outlier_early_does_not_pin_the_approach() {
    let p = tb3_params();
    // The log gradient 2 m from a 0.5 m lamp: 0.50 /m; at its largest (0.29 m) 1.9 /m.
    // One reading 1.6x the light at 0.3 s: 0.47 in the objective, 5 of the sensor's sigmas
    // there (2 % + 10 lx of 106 lx), 10 of the model's.
    for seed in 1..=3 {
        let (clean, clean_ref, clean_near) = lamp_run(p, 0.3, 1.0, seed);
        let (hit, hit_ref, hit_near) = lamp_run(p, 0.3, 1.6, seed);
        let (clean, hit) = (clean.unwrap(), hit.unwrap());
        // Neither the reference nor the near latch takes the outlier: within 3 s of it the
        // reference stays under the true gradient there, and near comes as late as without it.
        assert!(hit_ref < 0.5, "seed {seed}: reference {hit_ref:.2} /m after the outlier (clean {clean_ref:.2})");
        assert!(hit_near.unwrap() > 3.0 && clean_near.unwrap() > 3.0, "seed {seed}: near at {hit_near:?}");
        // And the approach is not pinned (the pinned runs crawled for a minute; the old
        // rule's below never arrives): it settles within 8 s of the clean run, by 30 s.
        eprintln!("seed {seed}: settled {hit:.1} s (clean {clean:.1}), reference {hit_ref:.2} /m, near {hit_near:?}");
        assert!(hit < clean + 8.0 && hit < 30.0, "seed {seed}: settled {hit:.1} s, clean {clean:.1} s");
    }
    // The rule before issue 25 (no prior, no hold) takes the outlier as the lamp's gradient.
    let mut old = p;
    let h = old.esc.homing.as_mut().unwrap();
    (h.noise_prior, h.noise_prior_s, h.reference_hold_s) = (1.0, 0.0, 0.0);
    // It latches near within the first 0.4 s, takes 1-3 /m as the lamp's gradient and crawls:
    // not within 0.1 m in 40 s.
    let (old_settle, old_ref, old_near) = lamp_run(old, 0.3, 1.6, 1);
    eprintln!("old rule: settled {old_settle:?}, reference {old_ref:.2} /m, near {old_near:?}");
    assert!(old_ref > 0.8 && old_near.unwrap() < 0.4, "old rule: reference {old_ref:.2}, near {old_near:?}");
    assert_eq!(old_settle, None);
}

/// The still finish's evidence: a dither circling a fixed centre (12 mm, the dither of 0.02 at
/// 3 rad/s) is still once two whole blocks of two dither periods have passed; a centre
/// creeping at 5 mm/s (the approach 0.05 m from a 0.8 m lamp with a third of its confidence)
/// never is.
#[test]
fn a_circling_point_is_still_after_two_blocks_and_a_creeping_one_never() {
    let period_s = std::f64::consts::TAU / 3.0;
    let h = HomingParams { stall_radius_m: 0.005, stall_hold_s: 2.0 * period_s, ..homing() };
    let circle = |t: f64, centre_x: f64| [centre_x + 0.012 * (3.0 * t).sin(), -0.012 * (3.0 * t).cos()];
    let mut s = Stall::default();
    let mut still_at = None;
    let mut t = 0.0;
    while t < 16.0 {
        s.update(&h, t, circle(t, 0.3));
        if s.is_still() && still_at.is_none() {
            still_at = Some(t);
        }
        t += 0.02;
    }
    let at = still_at.unwrap();
    assert!(
        (2.0 * h.stall_hold_s..2.0 * h.stall_hold_s + 0.05).contains(&at),
        "still at {at:.2} s, expected after two blocks"
    );
    let mut s = Stall::default();
    let mut t = 0.0;
    while t < 60.0 {
        s.update(&h, t, circle(t, 0.3 + 0.005 * t));
        assert!(!s.is_still(), "a centre moving 15 mm per block is not still (t {t:.2})");
        t += 0.02;
    }
    // A reset forgets the blocks.
    let mut s = Stall::default();
    let mut t = 0.0;
    while t < 9.0 {
        s.update(&h, t, circle(t, 0.3));
        t += 0.02;
    }
    assert!(s.is_still());
    s.reset();
    assert!(!s.is_still());
}

/// Still (the path) finds at once with a live sensor, whatever the dither and the estimate;
/// a sensor that has not changed within `found_hold_s` never finds that way.
#[test]
fn the_still_finish_needs_a_live_sensor() {
    let h = homing();
    let wide = [[0.25, 0.0], [0.0, 0.25]];
    let mut f = Finish::new(h);
    // Changing values, a large dither and an uncertain estimate: found on the first still tick.
    for (k, v) in [1000.0, 1004.0, 1000.0].into_iter().enumerate() {
        let t = 0.02 * k as f64;
        f.on_measurement(t, v, f64::ln(v), 1e-4);
        assert!(!f.on_tick_with(t, [0.05; 2], [0.2, 0.0], &wide, false, f64::INFINITY));
    }
    assert!(f.on_tick_with(0.05, [0.05; 2], [0.2, 0.0], &wide, true, f64::INFINITY));
    assert!(f.is_found());
    // A value frozen for longer than the hold: still is not enough.
    let mut f = Finish::new(h);
    let mut t = 0.0;
    f.on_measurement(t, 1000.0, f64::ln(1000.0), 1e-4);
    f.on_measurement(t + 0.02, 1004.0, f64::ln(1004.0), 1e-4);
    while t < 1.5 * h.found_hold_s + 0.1 {
        t += 0.02;
        f.on_measurement(t, 1004.0, f64::ln(1004.0), 1e-4);
    }
    assert!(!f.on_tick_with(t, [0.05; 2], [0.0; 2], &wide, true, f64::INFINITY));
    assert!(!f.is_found());
}

/// Drives the displacement-model filter 3 m along x at 0.2 m/s (with a 3 cm wiggle) through a
/// linear field of gradient `grad` under noise of `noise` per sample; returns the estimate and
/// its covariance.
fn drive_through(q_grad_ref: f64, grad: [f64; 2], noise: f64, seed: u64) -> ([f64; 2], [[f64; 2]; 2]) {
    let mut p = ControllerParams::seed_sim().gekf;
    p.model = MeasurementModel::Displacement;
    p.r = noise * noise;
    p.state_noise = Some(StateNoise { q_grad_ref, ..state_noise() });
    let mut g = Gekf::new(p, 3.0, 0.5);
    let zero = DitherGains { c_fx: 0.0, c_fy: 0.0, a_x: 0.0, a_y: 0.0 };
    let mut gauss = Gauss::new(seed);
    for i in 0..750 {
        let t = f64::from(i) * 0.02;
        let point = [0.2 * t + 0.03 * (3.0 * t).cos(), 0.03 * (3.0 * t).sin()];
        let y = 5.0 + grad[0] * point[0] + grad[1] * point[1] + noise * gauss.next();
        let out = g.observe(Observation { t_s: t, y, gains: zero, point: Some(point), extra_var: 0.0 });
        assert_ne!(out, UpdateOutcome::Reset);
    }
    (g.gradient(), g.gradient_covariance())
}

/// Far from a lamp (a weak gradient, docs/derivation.md section 6) `q_grad_ref` lets the
/// filter average along metres of path; near one (a gradient it is sure of) the per-metre
/// noise is the constant intensity's, so the estimate follows a field that curves fast.
#[test]
fn a_weak_gradient_is_averaged_over_the_path_and_a_strong_one_keeps_the_full_noise() {
    let weak = [0.05, 0.02];
    let mut ratios = Vec::new();
    for seed in 1..=12 {
        let (est_const, cov_const) = drive_through(0.0, weak, 0.05, seed);
        let (est_ref, cov_ref) = drive_through(0.7, weak, 0.05, seed);
        ratios.push(cov_ref[0][0] / cov_const[0][0]);
        assert!((est_ref[0] - weak[0]).abs() < 3.0 * cov_ref[0][0].sqrt(), "seed {seed}: {est_ref:?} {cov_ref:?}");
        assert!((est_const[0] - weak[0]).abs() < 3.0 * cov_const[0][0].sqrt(), "seed {seed}: {est_const:?}");
    }
    // Along the drive the constant intensity forgets within centimetres: sigma ~0.1 /m, twice
    // the gradient; scaled, it is a fraction of that (the scale follows the estimate, so the
    // fraction varies with the noise drawn: judged over seeds).
    ratios.sort_by(f64::total_cmp);
    assert!(ratios[ratios.len() / 2] < 0.25, "median variance ratio: {ratios:?}");
    assert!(ratios[ratios.len() - 1] < 0.5, "worst variance ratio: {ratios:?}");
    // A strong gradient: sure of it within the first metre, then the same noise as constant.
    let strong = [1.0, -0.5];
    let (est_const, cov_const) = drive_through(0.0, strong, 0.05, 1);
    let (est_ref, cov_ref) = drive_through(0.7, strong, 0.05, 1);
    for i in 0..2 {
        let r = cov_ref[i][i] / cov_const[i][i];
        assert!((r - 1.0).abs() < 0.05, "component {i}: {cov_ref:?} vs {cov_const:?}");
        assert!((est_ref[i] - est_const[i]).abs() < 0.05 * strong[i].abs(), "{est_ref:?} vs {est_const:?}");
    }
}

/// The dither's backward half yields to an approach the estimate earns, in proportion to its
/// speed; its sideways part and its forward half never do, the exploring floor earns nothing,
/// and without `dither_yield` nothing changes.
#[test]
fn the_dither_yields_its_backward_half_to_the_approach_in_proportion_to_speed() {
    use lightseek_core::homing::yield_dither;
    let h = HomingParams { dither_yield: 2.0, ..homing() };
    let top = h.speed_mps;
    let full = [top, 0.0];
    // Backward and sideways: the backward part goes at speed, the sideways part stays.
    assert_eq!(yield_dither(&h, [-0.05, 0.03], full, top), [0.0, 0.03]);
    // Forward: untouched.
    assert_eq!(yield_dither(&h, [0.05, 0.03], full, top), [0.05, 0.03]);
    // A quarter of the top speed earned, dither_yield 2: half the backward part stays.
    let v = [0.0, -0.25 * top];
    assert_eq!(yield_dither(&h, [-0.04, 0.0], v, 0.25 * top), [-0.04, 0.0], "sideways to the approach");
    let d = yield_dither(&h, [0.0, 0.04], v, 0.25 * top);
    assert!((d[1] - 0.02).abs() < 1e-15 && d[0] == 0.0, "{d:?}");
    // The exploring floor's speed, earned by nothing: the seed's dither.
    assert_eq!(yield_dither(&h, [-0.05, 0.03], [h.explore_speed_mps, 0.0], 0.0), [-0.05, 0.03]);
    // Off, or no approach: the seed's dither.
    let off = HomingParams { dither_yield: 0.0, ..h };
    assert_eq!(yield_dither(&off, [-0.05, 0.03], full, top), [-0.05, 0.03]);
    assert_eq!(yield_dither(&h, [-0.05, 0.03], [0.0, 0.0], top), [-0.05, 0.03]);
    assert_eq!(yield_dither(&h, [-0.05, 0.03], [f64::NAN, 0.0], top), [-0.05, 0.03]);
}

/// Under lamps of any height the height rule passes the finish where the lamp's gradient is
/// the same share of the largest one met, so within one radius: `found_grad` alone passes
/// ever farther out as the lamp rises.
#[test]
fn the_finish_passes_within_one_radius_whatever_the_lamps_height() {
    let h = HomingParams { found_ref_grad: 0.5, ..homing() };
    assert_eq!(Finish::small_grad(&h, 2.0), h.found_grad);
    assert_eq!(Finish::small_grad(&h, 0.25), 0.25 * h.found_grad);
    assert_eq!(Finish::small_grad(&h, -1.0), 0.0);
    assert_eq!(Finish::small_grad(&HomingParams { found_ref_grad: 0.0, ..h }, 0.1), h.found_grad);
    // An inverse-square lamp at height z: |grad ln I| = 2 r / (r^2 + z^2), at most 1 / z (at
    // r = z); the reference taken as that maximum (the shipped rule's reference is a held
    // lower bound, about half of it: docs/derivation.md section 7), so scaled below 2 /m.
    let h = HomingParams { found_ref_grad: 2.0, ..h };
    let radius = |z: f64, threshold: f64| {
        // The radius inside the peak where the gradient equals the threshold.
        let (mut lo, mut hi) = (0.0, z);
        for _ in 0..60 {
            let r = 0.5 * (lo + hi);
            if 2.0 * r / (r * r + z * z) < threshold { lo = r } else { hi = r }
        }
        lo
    };
    let tall: Vec<f64> = [0.6, 0.9, 1.2, 1.8].iter().map(|&z| radius(z, Finish::small_grad(&h, 1.0 / z))).collect();
    for r in &tall {
        assert!((r - tall[0]).abs() < 0.01 * tall[0], "{tall:?}");
    }
    let plain: Vec<f64> = [0.6, 0.9, 1.2, 1.8].iter().map(|&z| radius(z, h.found_grad)).collect();
    assert!(plain[3] > 8.0 * plain[0], "{plain:?}");
}
