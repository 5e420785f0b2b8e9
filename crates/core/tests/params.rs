//! Every parameter rule has a rejection test that checks the parameter is named.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::{ControllerParams, Esc, Objective};

fn rejects(param: &str, mutate: impl FnOnce(&mut ControllerParams)) {
    let mut p = ControllerParams::seed_sim();
    mutate(&mut p);
    let err = p.validate().expect_err(&format!("{param} should be rejected"));
    // The key from the file's root: core's parameters sit in `[controller]`.
    let key = format!("controller.{param}");
    assert_eq!(err.key, key, "wrong parameter named: {err}");
    assert!(err.to_string().contains(&format!("`{key}`")), "message must name the parameter: {err}");
    assert!(Esc::new(p).is_err(), "Esc::new must refuse what validate refuses");
}

#[test]
fn seed_sim_is_valid() {
    ControllerParams::seed_sim().validate().unwrap();
}

#[test]
fn omega_must_be_positive_and_finite() {
    rejects("esc.omega_radps", |p| p.esc.omega_radps = 0.0);
    rejects("esc.omega_radps", |p| p.esc.omega_radps = -30.0);
    rejects("esc.omega_radps", |p| p.esc.omega_radps = f64::NAN);
    rejects("esc.omega_radps", |p| p.esc.omega_radps = f64::INFINITY);
}

#[test]
fn dt_must_be_much_smaller_than_the_dither_period() {
    // Period at w = 30 is 0.209 s; at most 10 % of it.
    rejects("dt_s", |p| p.dt_s = 0.0);
    rejects("dt_s", |p| p.dt_s = -0.001);
    rejects("dt_s", |p| p.dt_s = 0.03);
    rejects("dt_s", |p| p.dt_s = f64::NAN);
    let mut ok = ControllerParams::seed_sim();
    ok.dt_s = 0.02;
    ok.sample_period_s = 0.02;
    ok.validate().unwrap();
}

#[test]
fn sample_period_rules() {
    // The seed's own T_out = 0.1 s is half the dither period: refused.
    rejects("sample_period_s", |p| p.sample_period_s = 0.1);
    rejects("sample_period_s", |p| p.sample_period_s = 0.0);
    rejects("sample_period_s", |p| p.sample_period_s = 0.0005);
}

#[test]
fn gains_and_amplitudes() {
    rejects("esc.c", |p| p.esc.c = 0.0);
    rejects("esc.c", |p| p.esc.c = f64::NAN);
    rejects("esc.a0[0]", |p| p.esc.a0[0] = 0.0);
    rejects("esc.a0[1]", |p| p.esc.a0[1] = -1.0);
    rejects("esc.a0[0]", |p| p.esc.a0[0] = 20.0);
    rejects("esc.a_max", |p| p.esc.a_max = 0.0);
    rejects("esc.alpha[0]", |p| p.esc.alpha[0] = -0.1);
    rejects("esc.alpha[1]", |p| p.esc.alpha[1] = f64::INFINITY);
}

#[test]
fn lambda_must_not_be_negative() {
    rejects("esc.lambda_per_s[0]", |p| p.esc.lambda_per_s[0] = -0.01);
    rejects("esc.lambda_per_s[1]", |p| p.esc.lambda_per_s[1] = f64::NAN);
}

#[test]
fn filters() {
    rejects("esc.hpf.h_radps[0]", |p| p.esc.hpf.h_radps[0] = 0.0);
    rejects("esc.hpf.h_radps[1]", |p| p.esc.hpf.h_radps[1] = -1.0);
    rejects("esc.hpf.h_radps[0]", |p| {
        p.esc.hpf.enabled = false;
        p.esc.hpf.h_radps[0] = f64::NAN;
    });
    rejects("esc.grad_lpf_tau_s", |p| p.esc.grad_lpf_tau_s = -1.0);
    rejects("esc.objective.floor", |p| p.esc.objective = Objective::Log { floor: 0.0 });
}

#[test]
fn gekf_rules() {
    rejects("gekf.r", |p| p.gekf.r = 0.0);
    rejects("gekf.r", |p| p.gekf.r = -0.5);
    rejects("gekf.q", |p| p.gekf.q = -0.05);
    rejects("gekf.p0", |p| p.gekf.p0 = 0.0);
    rejects("gekf.n_substeps", |p| p.gekf.n_substeps = 0);
    rejects("gekf.p_max", |p| p.gekf.p_max = 1.0);
    rejects("gekf.max_interval_fraction", |p| p.gekf.max_interval_fraction = 0.0);
    rejects("gekf.max_interval_fraction", |p| p.gekf.max_interval_fraction = 0.9);
}

#[test]
fn params_round_trip_through_toml() {
    let p = ControllerParams::seed_sim();
    let text = toml::to_string(&p).unwrap();
    let back: ControllerParams = toml::from_str(&text).unwrap();
    assert_eq!(p, back);
    let bad = text.replace("omega_radps", "omega");
    let err = toml::from_str::<ControllerParams>(&bad).unwrap_err().to_string();
    assert!(err.contains("omega"), "unknown or missing key must be named: {err}");
}
