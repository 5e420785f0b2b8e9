//! Validated controller parameters.
//!
//! Every field is plain data that a TOML preset can describe; [`ControllerParams::validate`]
//! checks each rule and names the parameter that broke it, so nothing invalid reaches the
//! control law.

use serde::{Deserialize, Serialize};

/// How the dither amplitudes `a_x`, `a_y` evolve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Design {
    /// Constant amplitudes (Dürr et al. 2013, the seed's "literature design").
    Classic,
    /// `a' = -lam (a - J)`, `J = alpha |grad_hat|` from the GEKF (the seed's design).
    Gekf,
    /// `a' = -lam a`: the GEKF design with `J = 0`, i.e. pure amplitude decay. A control
    /// experiment that isolates what the gradient estimate contributes.
    Decay,
}

impl std::fmt::Display for Design {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Design::Classic => "classic",
            Design::Gekf => "gekf",
            Design::Decay => "decay",
        })
    }
}

impl std::str::FromStr for Design {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "classic" => Ok(Design::Classic),
            "gekf" => Ok(Design::Gekf),
            "decay" => Ok(Design::Decay),
            other => Err(format!("unknown design `{other}` (expected gekf, classic or decay)")),
        }
    }
}

/// Which GEKF measurement model to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeasurementModel {
    /// First-order Chen-Fliess model derived from the dynamics actually integrated
    /// (docs/derivation.md).
    Consistent,
    /// The seed's eq. (eg3meas1) and its Jacobian as printed: sin/cos and a_x/a_y swapped
    /// and `f` itself in place of the high-passed signal. Kept for comparison only.
    SeedLiteral,
}

/// Initial state of the high-pass filters' internal low-pass `z`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HpfInit {
    /// `z(0) = 0`: the first output is the full measurement, a large initial kick.
    Zero,
    /// `z(0) = f(0)`: the filter starts in steady state, the output starts at zero.
    SteadyState,
}

/// Transform applied to the raw sensor value before it enters the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Objective {
    /// `f = value`.
    Linear,
    /// `f = ln(max(value, floor))`: light intensity spans decades; the log flattens that.
    Log {
        /// Values below this are clamped before the log (same unit as the sensor value).
        floor: f64,
    },
}

impl Objective {
    /// The objective the controller climbs, for a raw sensor value.
    pub fn apply(&self, value: f64) -> f64 {
        match *self {
            Objective::Linear => value,
            Objective::Log { floor } => value.max(floor).ln(),
        }
    }
}

/// Per-channel high-pass filters `F = f - z`, `z' = h (f - z)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HpfParams {
    /// Without the HPF, `Fx = Fy = f` and `c f*` keeps a large dither forever.
    pub enabled: bool,
    /// Corner frequencies `[h1 (x channel), h2 (y channel)]` in rad/s.
    pub h_radps: [f64; 2],
    /// Zero state or steady state at the first sample.
    pub init: HpfInit,
}

/// The extremum seeking controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EscParams {
    /// Classic, GEKF or decay.
    pub design: Design,
    /// Dither frequency w.
    pub omega_radps: f64,
    /// Gain c on the objective's vector field.
    pub c: f64,
    /// Initial amplitudes `[a_x(0), a_y(0)]`; the classic design keeps them constant.
    pub a0: [f64; 2],
    /// Adaptation rates `[lam_x, lam_y]` in 1/s.
    pub lambda_per_s: [f64; 2],
    /// `J = alpha |grad_hat|` per component.
    pub alpha: [f64; 2],
    /// Upper bound on each amplitude, so a wild gradient estimate cannot command a huge dither.
    pub a_max: f64,
    /// The per-channel high-pass filters.
    pub hpf: HpfParams,
    /// Time constant of the optional first-order low-pass on the gradient estimate; 0 = off.
    pub grad_lpf_tau_s: f64,
    /// The raw value to objective transform.
    pub objective: Objective,
}

/// The Geometric-based Extended Kalman Filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GekfParams {
    /// Consistent (derived) or the seed's literal measurement model.
    pub model: MeasurementModel,
    /// Initial covariance, `P0 = p0 I`.
    pub p0: f64,
    /// Process noise, `Q = q I`.
    pub q: f64,
    /// Measurement noise variance R.
    pub r: f64,
    /// Euler sub-steps of the prediction between two measurements.
    pub n_substeps: u32,
    /// A covariance diagonal above this counts as divergence and resets the filter.
    pub p_max: f64,
    /// Intervals longer than this fraction of the dither period break the first-order model:
    /// the filter re-anchors instead of updating (a sensor gap).
    pub max_interval_fraction: f64,
}

/// Everything the control tick needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerParams {
    /// Control tick period.
    pub dt_s: f64,
    /// Nominal interval between sensor samples (the GEKF's measurement interval).
    pub sample_period_s: f64,
    /// The controller.
    pub esc: EscParams,
    /// Its gradient estimator.
    pub gekf: GekfParams,
}

/// The smallest allowed ratio of dither period to tick or sample period.
///
/// The dither must be sampled finely for the averaged (Lie bracket) behaviour and the
/// first-order measurement model to hold; 10 samples per period keeps the per-interval phase
/// change below 0.63 rad.
pub const MIN_SAMPLES_PER_PERIOD: f64 = 10.0;

/// The rule a parameter broke.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid parameter `{param}` = {value}: {rule}")]
pub struct ParamError {
    /// Dotted path of the parameter, as in the TOML preset.
    pub param: &'static str,
    /// The offending value, formatted.
    pub value: String,
    /// What the value must satisfy.
    pub rule: String,
}

fn finite(param: &'static str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() { Ok(v) } else { Err(ParamError { param, value: v.to_string(), rule: "must be finite".into() }) }
}

fn positive(param: &'static str, v: f64) -> Result<f64, ParamError> {
    finite(param, v)?;
    if v > 0.0 { Ok(v) } else { Err(ParamError { param, value: v.to_string(), rule: "must be > 0".into() }) }
}

fn non_negative(param: &'static str, v: f64) -> Result<f64, ParamError> {
    finite(param, v)?;
    if v >= 0.0 { Ok(v) } else { Err(ParamError { param, value: v.to_string(), rule: "must be >= 0".into() }) }
}

impl ControllerParams {
    /// Checks every rule; the first violation is returned, naming the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        let e = &self.esc;
        let omega = positive("esc.omega_radps", e.omega_radps)?;
        let period_s = std::f64::consts::TAU / omega;
        for (param, v) in [("dt_s", self.dt_s), ("sample_period_s", self.sample_period_s)] {
            positive(param, v)?;
            if v * MIN_SAMPLES_PER_PERIOD > period_s {
                return Err(ParamError {
                    param,
                    value: v.to_string(),
                    rule: format!(
                        "must be much smaller than the dither period 2 pi / omega = {period_s:.4} s \
                         (at most {:.4} s, {MIN_SAMPLES_PER_PERIOD} per period)",
                        period_s / MIN_SAMPLES_PER_PERIOD
                    ),
                });
            }
        }
        if self.sample_period_s < self.dt_s {
            return Err(ParamError {
                param: "sample_period_s",
                value: self.sample_period_s.to_string(),
                rule: format!("must be >= dt_s = {} (one sample per tick at most)", self.dt_s),
            });
        }
        positive("esc.c", e.c)?;
        positive("esc.a0[0]", e.a0[0])?;
        positive("esc.a0[1]", e.a0[1])?;
        non_negative("esc.lambda_per_s[0]", e.lambda_per_s[0])?;
        non_negative("esc.lambda_per_s[1]", e.lambda_per_s[1])?;
        non_negative("esc.alpha[0]", e.alpha[0])?;
        non_negative("esc.alpha[1]", e.alpha[1])?;
        positive("esc.a_max", e.a_max)?;
        for (param, a0) in [("esc.a0[0]", e.a0[0]), ("esc.a0[1]", e.a0[1])] {
            if a0 > e.a_max {
                return Err(ParamError {
                    param,
                    value: a0.to_string(),
                    rule: format!("must be <= esc.a_max = {}", e.a_max),
                });
            }
        }
        if e.hpf.enabled {
            positive("esc.hpf.h_radps[0]", e.hpf.h_radps[0])?;
            positive("esc.hpf.h_radps[1]", e.hpf.h_radps[1])?;
        } else {
            finite("esc.hpf.h_radps[0]", e.hpf.h_radps[0])?;
            finite("esc.hpf.h_radps[1]", e.hpf.h_radps[1])?;
        }
        non_negative("esc.grad_lpf_tau_s", e.grad_lpf_tau_s)?;
        if let Objective::Log { floor } = e.objective {
            positive("esc.objective.floor", floor)?;
        }
        let g = &self.gekf;
        positive("gekf.p0", g.p0)?;
        non_negative("gekf.q", g.q)?;
        positive("gekf.r", g.r)?;
        if g.n_substeps == 0 {
            return Err(ParamError { param: "gekf.n_substeps", value: "0".into(), rule: "must be >= 1".into() });
        }
        positive("gekf.p_max", g.p_max)?;
        if g.p_max <= g.p0 {
            return Err(ParamError {
                param: "gekf.p_max",
                value: g.p_max.to_string(),
                rule: format!("must be > gekf.p0 = {}", g.p0),
            });
        }
        let frac = positive("gekf.max_interval_fraction", g.max_interval_fraction)?;
        if frac > 0.5 {
            return Err(ParamError {
                param: "gekf.max_interval_fraction",
                value: frac.to_string(),
                rule: "must be <= 0.5 (K = (2/sqrt w) sin(w dt/2) loses meaning beyond half a period)".into(),
            });
        }
        Ok(())
    }

    /// The seed's phase-1 simulation parameters (BRIEF section 1), at a 1 kHz tick and a
    /// 0.01 s measurement interval.
    pub fn seed_sim() -> Self {
        ControllerParams {
            dt_s: 0.001,
            sample_period_s: 0.01,
            esc: EscParams {
                design: Design::Gekf,
                omega_radps: 30.0,
                c: 0.3,
                a0: [1.0, 1.0],
                lambda_per_s: [0.015, 0.0995],
                alpha: [1.0, 1.0],
                a_max: 10.0,
                hpf: HpfParams { enabled: true, h_radps: [1.0, 1.0], init: HpfInit::Zero },
                grad_lpf_tau_s: 0.0,
                objective: Objective::Linear,
            },
            gekf: GekfParams {
                model: MeasurementModel::Consistent,
                p0: 4.0,
                q: 0.05,
                r: 0.5,
                n_substeps: 10,
                p_max: 1e6,
                max_interval_fraction: 0.25,
            },
        }
    }
}
