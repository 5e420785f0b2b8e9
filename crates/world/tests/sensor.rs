//! The light sensor model: sample clock, latency, noise, quantisation, limits, first-reading flag.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_world::{InvalidValue, LightSensor, LightSensorModel, SensorReading};

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Polls at 1 kHz for `steps` steps with a constant true value; returns the deliveries as
/// (poll time, reading).
fn run(sensor: &mut LightSensor, steps: u64, value: f64) -> Vec<(f64, SensorReading)> {
    let mut out = Vec::new();
    for i in 0..steps {
        let t = i as f64 * 0.001;
        if let Some(r) = sensor.poll_value(t, value) {
            out.push((t, r));
        }
    }
    out
}

fn stats(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// 10^5 readings of a constant true value, one per period.
fn samples(model: LightSensorModel, value: f64) -> Vec<f64> {
    let mut s = LightSensor::new(model).unwrap();
    (0..100_000).filter_map(|k| s.poll_value(k as f64 * model.period_s, value)).map(|r| r.value).collect()
}

#[test]
fn fifty_hz_gives_500_readings_in_10_s() {
    let mut s = LightSensor::new(LightSensorModel::ideal(0.02)).unwrap();
    let out = run(&mut s, 10_000, 42.0);
    assert_eq!(out.len(), 500);
    for (k, (t, r)) in out.iter().enumerate() {
        assert!(close(r.t_measured_s, k as f64 * 0.02, 1e-9), "{k}: {r:?}");
        assert_eq!(r.t_delivered_s, r.t_measured_s);
        assert_eq!(*t, r.t_measured_s);
        assert_eq!(r.value, 42.0);
    }
}

#[test]
fn closure_is_only_evaluated_at_sample_instants() {
    let mut s = LightSensor::new(LightSensorModel::ideal(0.02)).unwrap();
    let mut calls = 0;
    for i in 0..10_000 {
        let t = i as f64 * 0.001;
        let _ = s.poll(t, || {
            calls += 1;
            t * 2.0
        });
    }
    assert_eq!(calls, 500);
}

#[test]
fn latency_delays_delivery() {
    let model = LightSensorModel { latency_s: 0.035, ..LightSensorModel::ideal(0.02) };
    let mut s = LightSensor::new(model).unwrap();
    let out = run(&mut s, 10_000, 1.0);
    // The reading taken at 9.98 s is due at 10.015 s, after the run ends.
    assert_eq!(out.len(), 499);
    assert_eq!(s.pending(), 1);
    for (k, (t, r)) in out.iter().enumerate() {
        assert!(close(r.t_measured_s, k as f64 * 0.02, 1e-9));
        assert!(close(r.t_delivered_s - r.t_measured_s, 0.035, 1e-12));
        assert!(close(*t, r.t_delivered_s, 1e-9), "delivered at {t}, due {r:?}");
    }
}

#[test]
fn latency_longer_than_the_period_keeps_order() {
    let model = LightSensorModel { latency_s: 0.1, ..LightSensorModel::ideal(0.02) };
    let mut s = LightSensor::new(model).unwrap();
    let mut out = Vec::new();
    for i in 0..1000 {
        let t = i as f64 * 0.001;
        if let Some(r) = s.poll_value(t, t) {
            out.push((t, r));
        }
    }
    // Samples at 0, 0.02, ..., 0.98; those up to 0.88 are delivered within 1 s.
    assert_eq!(out.len(), 45);
    assert_eq!(s.pending(), 5);
    assert_eq!(s.dropped(), 0);
    for (k, (t, r)) in out.iter().enumerate() {
        assert!(close(r.value, k as f64 * 0.02, 1e-9));
        assert!(close(*t, k as f64 * 0.02 + 0.1, 1e-9));
    }
}

#[test]
fn phase_shifts_the_sample_grid() {
    let model = LightSensorModel { phase_s: 0.005, ..LightSensorModel::ideal(0.01) };
    let mut s = LightSensor::new(model).unwrap();
    let out = run(&mut s, 100, 0.0);
    assert_eq!(out.len(), 10);
    assert!(close(out[0].1.t_measured_s, 0.005, 1e-12));
    assert!(close(out[9].1.t_measured_s, 0.095, 1e-9));
}

#[test]
fn relative_noise_std_matches_the_setting() {
    let model = LightSensorModel { noise_rel: 0.01, seed: 7, ..LightSensorModel::ideal(0.001) };
    let xs = samples(model, 1000.0);
    assert_eq!(xs.len(), 100_000);
    let (mean, std) = stats(&xs);
    assert!(close(mean, 1000.0, 0.15), "mean {mean}");
    assert!(close(std, 10.0, 0.2), "std {std}");
}

#[test]
fn absolute_and_combined_noise() {
    let model = LightSensorModel { noise_abs: 2.0, seed: 11, ..LightSensorModel::ideal(0.001) };
    let (mean, std) = stats(&samples(model, 0.0));
    assert!(close(mean, 0.0, 0.03), "mean {mean}");
    assert!(close(std, 2.0, 0.04), "std {std}");

    // 1 % of 300 and 4 absolute add in quadrature: 5.
    let model = LightSensorModel { noise_rel: 0.01, noise_abs: 4.0, seed: 3, ..LightSensorModel::ideal(0.001) };
    let (mean, std) = stats(&samples(model, 300.0));
    assert!(close(mean, 300.0, 0.08), "mean {mean}");
    assert!(close(std, 5.0, 0.1), "std {std}");
}

#[test]
fn same_seed_same_noise() {
    let model = LightSensorModel { noise_rel: 0.05, seed: 99, ..LightSensorModel::ideal(0.02) };
    let a = samples(model, 500.0);
    let b = samples(model, 500.0);
    assert_eq!(a, b);
    let c = samples(LightSensorModel { seed: 100, ..model }, 500.0);
    assert_ne!(a, c);
    // Noise actually varies.
    assert_ne!(a[0], a[1]);
}

#[test]
fn bh1750_quantises_and_saturates() {
    let model = LightSensorModel::bh1750_high_res(1);
    assert!(model.validate().is_ok());
    let q = 1.0 / 1.2;
    let mut s = LightSensor::new(LightSensorModel { noise_rel: 0.0, ..model }).unwrap();
    // 100.2 lx = 120.24 counts -> 120 counts = 100 lx.
    let r = s.poll_value(0.0, 100.2);
    assert_eq!(r, None, "not delivered before the 60 ms latency");
    let r = s.poll_value(0.06, 0.0).unwrap();
    assert!(close(r.value, 100.0, 1e-9), "{r:?}");
    assert!(close(r.t_measured_s, 0.0, 0.0));
    // Saturation at 65535 counts and the floor at 0.
    let _ = s.poll_value(0.12, 1e6);
    assert!(close(s.poll_value(0.18, 0.0).unwrap().value, 65535.0 * q, 1e-6));
    let _ = s.poll_value(0.24, -5.0);
    assert_eq!(s.poll_value(0.30, 0.0).unwrap().value, 0.0);

    // With noise every value is still a whole number of counts.
    let mut s = LightSensor::new(model).unwrap();
    for k in 0..1000 {
        if let Some(r) = s.poll_value(k as f64 * 0.06, 500.0) {
            let counts = r.value / q;
            assert!(close(counts, counts.round(), 1e-6), "{r:?}");
        }
    }
}

#[test]
fn clamping_to_a_configured_range() {
    let model = LightSensorModel { min_value: Some(1.0), max_value: Some(10.0), ..LightSensorModel::ideal(0.01) };
    let mut s = LightSensor::new(model).unwrap();
    assert_eq!(s.poll_value(0.0, 20.0).unwrap().value, 10.0);
    assert_eq!(s.poll_value(0.01, -3.0).unwrap().value, 1.0);
    assert_eq!(s.poll_value(0.02, 5.5).unwrap().value, 5.5);
    // A NaN true value is not disguised as a bound.
    assert!(s.poll_value(0.03, f64::NAN).unwrap().value.is_nan());
}

#[test]
fn bad_models_are_named() {
    let bad = LightSensorModel::ideal(0.0);
    assert_eq!(bad.validate(), Err(InvalidValue::new("period_s", 0.0, "must be positive")));
    let bad = LightSensorModel { noise_rel: -0.1, ..LightSensorModel::default() };
    assert_eq!(bad.validate().unwrap_err().key(), "noise_rel");
    let bad = LightSensorModel { latency_s: 1.0, ..LightSensorModel::ideal(0.01) };
    assert!(bad.validate().unwrap_err().rule.starts_with("must be at most"));
    let bad = LightSensorModel { min_value: Some(5.0), max_value: Some(1.0), ..LightSensorModel::default() };
    assert_eq!(bad.validate().unwrap_err().key(), "max_value");
    let bad = LightSensorModel { quantum: f64::NAN, ..LightSensorModel::default() };
    assert_eq!(LightSensor::new(bad).unwrap_err().rule, "must be finite");
}

#[test]
fn model_parses_from_toml_with_defaults() {
    let m: LightSensorModel =
        toml::from_str("period_s = 0.02\nnoise_rel = 0.01\nmax_value = 54612.5\nseed = 5").unwrap();
    assert_eq!(m.period_s, 0.02);
    assert_eq!(m.noise_rel, 0.01);
    assert_eq!(m.max_value, Some(54612.5));
    assert_eq!(m.min_value, None);
    assert_eq!(m.latency_s, 0.0);
    assert_eq!(m.seed, 5);
    assert!(toml::from_str::<LightSensorModel>("rate_hz = 50").is_err());
}

#[test]
fn absurd_poll_times_do_not_panic() {
    let mut s = LightSensor::new(LightSensorModel::ideal(0.01)).unwrap();
    // A NaN time reaches no sample instant.
    assert_eq!(s.poll_value(f64::NAN, 1.0), None);
    assert_eq!(s.pending(), 0);
    // Infinite and backwards times are meaningless but must not panic.
    for t in [f64::INFINITY, f64::INFINITY, -1.0, f64::NEG_INFINITY] {
        let _ = s.poll_value(t, 1.0);
    }
}

#[test]
fn only_the_first_reading_is_flagged_first_after_reset() {
    let mut s = LightSensor::new(LightSensorModel::ideal(0.01)).unwrap();
    let flags: Vec<bool> =
        (0..50).filter_map(|k| s.poll_value(f64::from(k) * 0.001, 1.0)).map(|r| r.first_after_reset).collect();
    assert_eq!(flags.len(), 5);
    assert_eq!(flags, [true, false, false, false, false]);
}

#[test]
fn bh1750_low_res_reads_in_4_lx_steps() {
    let model = LightSensorModel::bh1750_low_res(5);
    assert!(model.validate().is_ok());
    assert_eq!(model.quantum, 4.0);
    assert!(close(model.period_s, 0.02, 0.0));
    // Noise-free and drift-free: 105.9 lx reads 104, 106.1 lx reads 108 (nearest step).
    let quiet = LightSensorModel { noise_rel: 0.0, noise_abs: 0.0, ambient_drift: 0.0, ..model };
    let mut s = LightSensor::new(quiet).unwrap();
    let _ = s.poll_value(0.0, 105.9);
    assert_eq!(s.poll_value(0.008, 0.0).unwrap().value, 104.0);
    let _ = s.poll_value(0.02, 106.1);
    assert_eq!(s.poll_value(0.028, 0.0).unwrap().value, 108.0);
    // A constant 106 lx under its full noise: every reading a multiple of 4 lx, within the
    // documented bound, and the mean unbiased within 0.1 lx (the noise, std 1.46 lx, dithers
    // the step) once the drift is off.
    let xs = samples(LightSensorModel { ambient_drift: 0.0, ..model }, 106.0);
    assert!(xs.iter().all(|v| close(v / 4.0, (v / 4.0).round(), 1e-9)));
    let (mean, std) = stats(&xs);
    assert!(close(mean, 106.0, 0.1), "mean {mean}");
    // 106 lx sits on a step boundary: with noise std hypot(1.06, 1) = 1.457 the readings are
    // mostly 104 or 108, std 2.048 (the Gaussian integrated over the 4 lx bins).
    assert!(close(std, 2.048, 0.03), "std {std}");
    let bound = model.error_bound(106.0);
    assert!(samples(model, 106.0).iter().all(|v| (v - 106.0).abs() <= bound), "bound {bound}");
}

#[test]
fn the_absolute_floor_is_the_noise_at_zero_light_and_measured_over_many_samples() {
    // 10 lx floor on an unquantised sensor: std 10 lx at 0 lx and at 1000 lx with 1 %
    // (hypot(10, 10) = 14.14 lx).
    let model = LightSensorModel { noise_abs: 10.0, seed: 21, ..LightSensorModel::ideal(0.001) };
    let (mean, std) = stats(&samples(model, 0.0));
    assert!(close(mean, 0.0, 0.15), "mean {mean}");
    assert!(close(std, 10.0, 0.15), "std {std}");
    let model = LightSensorModel { noise_rel: 0.01, ..model };
    let (_, std) = stats(&samples(model, 1000.0));
    assert!(close(std, 14.142, 0.2), "std {std}");
    assert!(close(model.noise_std(1000.0), 14.142, 1e-3));
}

#[test]
fn photodiode_adc_step_is_full_scale_over_1023() {
    let model = LightSensorModel::photodiode_adc(2000.0, 10, 3);
    assert!(model.validate().is_ok());
    assert!(close(model.quantum, 1.955_03, 1e-5), "{}", model.quantum);
    let quiet = LightSensorModel { noise_rel: 0.0, noise_abs: 0.0, ..model };
    let mut s = LightSensor::new(quiet).unwrap();
    // 100 lx = 51.15 counts -> 51 counts = 99.707 lx; above full scale it saturates.
    assert!(close(s.poll_value(0.0, 100.0).unwrap().value, 51.0 * 2000.0 / 1023.0, 1e-9));
    assert!(close(s.poll_value(0.01, 5000.0).unwrap().value, 2000.0, 1e-9));
    for v in samples(model, 700.0) {
        let counts = v / model.quantum;
        assert!(close(counts, counts.round(), 1e-6), "{v}");
    }
}

/// The drift alone: a noise-free, unquantised sensor at 50 Hz over `seconds`.
fn drift_trace(std: f64, tau_s: f64, seed: u64, seconds: f64) -> Vec<f64> {
    let model =
        LightSensorModel { ambient_drift: std, ambient_drift_tau_s: tau_s, seed, ..LightSensorModel::ideal(0.02) };
    let mut s = LightSensor::new(model).unwrap();
    let n = (seconds / 0.02).round() as u64;
    (0..n).filter_map(|k| s.poll_value(k as f64 * 0.02, 50.0)).map(|r| r.value - 50.0).collect()
}

#[test]
fn ambient_drift_is_bounded_slow_and_has_its_configured_size() {
    // 2 lx over 60 s: starts at 0, never beyond 3 std, moves at most ~0.1 lx per 20 ms
    // sample (std 2 sqrt(2 * 0.02 / 60) = 0.052 lx per step), and over a long run its
    // spread is the configured 2 lx.
    let xs = drift_trace(2.0, 60.0, 9, 20_000.0);
    assert_eq!(xs[0], 0.0);
    assert!(xs.iter().all(|d| d.abs() <= 6.0 + 1e-12));
    let max_step = xs.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
    assert!(max_step < 0.3, "largest 20 ms step {max_step} lx");
    let per_step = stats(&xs.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>()).1;
    assert!(close(per_step, 0.0516, 0.003), "per-step std {per_step}");
    let (mean, std) = stats(&xs[3000..]);
    assert!(mean.abs() < 0.4, "mean {mean}");
    assert!(close(std, 2.0, 0.25), "stationary std {std}");
    // Slow: over one 10 s window it moves far less than over the whole run.
    let ten_s = xs[..500].iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - xs[..500].iter().copied().fold(f64::INFINITY, f64::min);
    assert!(ten_s < 2.0, "10 s span {ten_s} lx");
}

#[test]
fn drift_off_leaves_the_noise_stream_unchanged_and_drift_on_is_seeded() {
    let base = LightSensorModel { noise_rel: 0.01, seed: 4, ..LightSensorModel::ideal(0.02) };
    // A model without drift reads exactly as before drift existed: same draws.
    let plain = samples(base, 300.0);
    let with_tau = samples(LightSensorModel { ambient_drift_tau_s: 5.0, ..base }, 300.0);
    assert_eq!(plain, with_tau);
    // Drift on: the noise draws are the same stream, the difference is the slow offset.
    let drifting = samples(LightSensorModel { ambient_drift: 1.0, ..base }, 300.0);
    assert_ne!(plain, drifting);
    assert_eq!(drifting, samples(LightSensorModel { ambient_drift: 1.0, ..base }, 300.0));
    assert!(drifting.iter().zip(&plain).all(|(a, b)| (a - b).abs() < 3.0 * 1.01 + 0.01));
    // Validation names the keys.
    let bad = LightSensorModel { ambient_drift: -1.0, ..base };
    assert_eq!(bad.validate().unwrap_err().key(), "ambient_drift");
    let bad = LightSensorModel { ambient_drift_tau_s: 0.0, ..base };
    assert_eq!(bad.validate().unwrap_err().key(), "ambient_drift_tau_s");
}
