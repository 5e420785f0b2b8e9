//! Validated controller parameters.
//!
//! Every field is plain data that a TOML preset can describe; [`ControllerParams::validate`]
//! checks each rule and names the parameter that broke it, so nothing invalid reaches the
//! control law.

use lightseek_config::InvalidValue;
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
    /// The GEKF design plus a direct approach: the estimated gradient also drives the sensor
    /// point (bounded speed, direction from the estimate, scaled by the filter's confidence);
    /// the dither excites the estimate and dies out by the seed's law; at the source it stops
    /// and reports found, and resumes when the light changes (`esc.homing`).
    Homing,
    /// The homing design's `J = 0` ablation: the estimator's gradient is replaced by zero
    /// everywhere the design uses it (the approach, the dither's target `alpha |grad|`, the
    /// lamp's nearness, the finish); the estimator still runs and its uncertainty still
    /// keeps the dither (`beta sigma`). What is left is the seed's dither-only seeking.
    #[serde(rename = "homing-j0")]
    HomingJ0,
}

impl Design {
    /// The homing design or its ablation: both need `[esc.homing]`.
    pub fn is_homing(self) -> bool {
        matches!(self, Design::Homing | Design::HomingJ0)
    }
}

impl std::fmt::Display for Design {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Design::Classic => "classic",
            Design::Gekf => "gekf",
            Design::Decay => "decay",
            Design::Homing => "homing",
            Design::HomingJ0 => "homing-j0",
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
            "homing" => Ok(Design::Homing),
            "homing-j0" => Ok(Design::HomingJ0),
            other => Err(format!("unknown design `{other}` (expected gekf, classic, decay, homing or homing-j0)")),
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
    /// `f(t2) = f(t1) + grad f . dp` with `dp` the measured displacement of the sensor point
    /// between the two samples (encoder odometry on the robot), not the commanded one: stays
    /// valid when the command is saturated, lagged, or has terms the dither model does not
    /// know (the homing design's approach). Without a measured point it falls back to the
    /// commanded dither displacement, i.e. the consistent model.
    Displacement,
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

/// The homing design's approach and finish (docs/derivation.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomingParams {
    /// Top speed of the approach term, m/s (the drive's saturation still applies on top).
    pub speed_mps: f64,
    /// Smallest reference gradient, obj/m: below the larger of it and the largest gradient met
    /// on the way the approach speed is proportional to the gradient, so it slows into the
    /// source.
    pub full_speed_grad: f64,
    /// Time constant with which the largest gradient met is forgotten, s.
    pub reference_memory_s: f64,
    /// Until a gradient of `full_speed_grad` was met (far from the lamp), the approach moves
    /// at least this fast along the estimate and the dither keeps its initial amplitude.
    pub explore_speed_mps: f64,
    /// Signal-to-noise ratio `abs(grad_hat) / sigma` at which the confidence is one half.
    pub snr_half: f64,
    /// Extra dither target per unit gradient uncertainty: `J += beta sigma` per component,
    /// so an estimate that is not known keeps the dither that makes it known.
    pub beta: f64,
    /// Finish: the dither counts as died out below this amplitude (both components).
    pub found_amplitude: f64,
    /// Finish: the gradient counts as small when `abs(grad_hat) + 2 sigma` is below this, obj/m.
    pub found_grad: f64,
    /// Finish: both conditions must hold this long before the robot stops and reports found.
    pub found_hold_s: f64,
    /// Resume: block length over which the objective is averaged while found.
    pub resume_window_s: f64,
    /// Resume: a block mean this many of its standard deviations away from the reference...
    pub resume_sigma: f64,
    /// ...and at least this far (obj) resumes seeking: ignores slow drift below it.
    pub resume_min_change: f64,
    /// Time constant over which the objective's noise is measured from successive samples,
    /// s; the estimator then uses the larger of that and the configured model
    /// (`gekf.state_noise`), so a sensor noisier than assumed does not make it overconfident
    /// (docs/derivation.md section 7). 0 = off: the model alone. Default 2 s: the noise is
    /// measured unless a config turns it off.
    #[serde(default = "default_noise_adapt_tau_s")]
    pub noise_adapt_tau_s: f64,
    /// The noise assumed before any is measured, as a multiple of the model's standard
    /// deviation (the measured ratio starts at its square): the estimator starts as unsure as
    /// the worst sensor it is meant for, so its first samples cannot make it confident.
    #[serde(default = "default_noise_prior")]
    pub noise_prior: f64,
    /// How many seconds of samples the starting assumption weighs against what is measured
    /// (default 0.5 s). 0: no prior, the model until 25 differences have been measured (the
    /// rule before issue 25, which a config must now ask for).
    #[serde(default = "default_noise_prior_s")]
    pub noise_prior_s: f64,
    /// A lower bound `abs(g) - 2 sigma` counts for the slow-down reference and the near latch
    /// only once it has held this long (the minimum over the last `reference_hold_s` to twice
    /// that), so no single sample sets them (default 1 s). 0: every tick's bound counts (the
    /// rule before issue 25).
    #[serde(default = "default_reference_hold_s")]
    pub reference_hold_s: f64,
    /// The still finish (docs/derivation.md section 7): once near, two successive blocks of
    /// `stall_hold_s` whose mean sensor points lie within this of each other stop the robot
    /// and report found (the path itself averages the approach's gradient). 0 (the default):
    /// off, the finish of the estimate alone. Not on in `tb3` (docs/tuning-tb3.md, "Issue 25,
    /// the still target").
    #[serde(default)]
    pub stall_radius_m: f64,
    /// The still finish's block length, s.
    #[serde(default)]
    pub stall_hold_s: f64,
    /// The approach's share of the drive (docs/derivation.md section 7): the dither's
    /// component against the approach's direction is scaled by
    /// `clamp(1 - dither_yield earned / speed_mps, 0, 1)` with `earned` the speed the estimate
    /// earns (not the exploring floor), so at speed the dither stops undoing the approach (it
    /// measures sideways; the drive measures along). 0 (the default): the dither as the seed's
    /// law has it; not on in `tb3` (docs/tuning-tb3.md).
    #[serde(default)]
    pub dither_yield: f64,
    /// The finish's height rule, obj/m: below an approach reference `g_ref` (the largest held
    /// gradient met, proportional to `1 / height` of the lamp) of this, the gradient counts as
    /// small only below `found_grad (g_ref / found_ref_grad)^2`. Near the source the gradient
    /// grows as `r / h^2`, so a fixed `found_grad` passes ever farther out under a taller lamp;
    /// scaled with `g_ref^2` it passes within the same radius (docs/derivation.md section 7).
    /// 0 (the default): `found_grad` alone.
    #[serde(default)]
    pub found_ref_grad: f64,
}

fn default_noise_adapt_tau_s() -> f64 {
    2.0
}

fn default_noise_prior() -> f64 {
    3.0
}

fn default_noise_prior_s() -> f64 {
    0.5
}

fn default_reference_hold_s() -> f64 {
    1.0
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
    /// The homing design's approach and finish; required by `design = "homing"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub homing: Option<HomingParams>,
}

/// The GEKF's prior and process noise in the state's own units: the gradient in obj/m, its
/// rate in obj/(m s), the objective in obj (docs/derivation.md section 6). With these the
/// state is the gradient itself rather than the seed's `K/2` times it, so the values do not
/// depend on the dither frequency or the sample interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateNoise {
    /// Prior variance of each gradient component, (obj/m)^2.
    pub p0_grad: f64,
    /// Prior variance of each gradient rate component, (obj/(m s))^2.
    pub p0_rate: f64,
    /// Prior variance of the objective, obj^2.
    pub p0_f: f64,
    /// Random-walk intensity on each gradient component, (obj/m)^2 per second.
    pub q_grad_per_s: f64,
    /// Random-walk intensity on each gradient component per metre the sensor point travels,
    /// (obj/m)^2 per m: the gradient of a fixed field changes where the sensor moves, not
    /// while it stands still.
    #[serde(default)]
    pub q_grad_per_m: f64,
    /// When above 0 (obj/m), the per-metre intensity is scaled by `min(1, E|g|^2 /
    /// q_grad_ref^2)`, `E|g|^2 = |g_hat|^2 + tr P_g`, until the filter has been sure of a
    /// gradient of `q_grad_ref / 3` (then full until a reset): far from a lamp the field's
    /// curvature is `~|g|^2 / 2`, so a weak gradient hardly changes along the path and is
    /// averaged over metres instead of centimetres (docs/derivation.md section 6). 0: a
    /// constant intensity.
    #[serde(default)]
    pub q_grad_ref: f64,
    /// Random-walk intensity on each gradient rate component, (obj/(m s))^2 per second.
    pub q_rate_per_s: f64,
    /// Random-walk intensity on the objective (model error, a changing lamp), obj^2 per second.
    pub q_f_per_s: f64,
    /// The sensor's relative noise (standard deviation / value) the filter assumes: with the
    /// log objective it adds `noise_rel^2 + (noise_abs / value)^2` to `r` per sample.
    #[serde(default)]
    pub noise_rel: f64,
    /// The sensor's absolute noise floor the filter assumes, in the sensor's unit (lx).
    #[serde(default)]
    pub noise_abs: f64,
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
    /// Prior and process noise in the state's units; when set, `p0` and `q` (the seed's,
    /// scaled by `K/2`) are not used and the state is the gradient itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_noise: Option<StateNoise>,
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

/// The table core's parameters sit in, in every file that holds them (a preset, lightseekd's
/// config): the keys [`ControllerParams::validate`] names start with it.
pub const TABLE: &str = "controller";

/// `value` of the parameter at `param` (relative to [`TABLE`]) breaks `rule`; the error names the
/// full dotted key.
fn invalid(param: &str, value: impl std::fmt::Display, rule: impl Into<String>) -> InvalidValue {
    InvalidValue::new(&format!("{TABLE}.{param}"), value, rule)
}

fn finite(param: &str, v: f64) -> Result<f64, InvalidValue> {
    if v.is_finite() { Ok(v) } else { Err(invalid(param, v, "must be finite")) }
}

fn positive(param: &str, v: f64) -> Result<f64, InvalidValue> {
    finite(param, v)?;
    if v > 0.0 { Ok(v) } else { Err(invalid(param, v, "must be > 0")) }
}

fn non_negative(param: &str, v: f64) -> Result<f64, InvalidValue> {
    finite(param, v)?;
    if v >= 0.0 { Ok(v) } else { Err(invalid(param, v, "must be >= 0")) }
}

impl ControllerParams {
    /// Checks every rule; the first violation is returned, naming the parameter by its dotted
    /// key from the file's root (`controller.esc.c`).
    pub fn validate(&self) -> Result<(), InvalidValue> {
        let e = &self.esc;
        let omega = positive("esc.omega_radps", e.omega_radps)?;
        let period_s = std::f64::consts::TAU / omega;
        for (param, v) in [("dt_s", self.dt_s), ("sample_period_s", self.sample_period_s)] {
            positive(param, v)?;
            if v * MIN_SAMPLES_PER_PERIOD > period_s {
                return Err(invalid(
                    param,
                    v,
                    format!(
                        "must be much smaller than the dither period 2 pi / omega = {period_s:.4} s \
                         (at most {:.4} s, {MIN_SAMPLES_PER_PERIOD} per period)",
                        period_s / MIN_SAMPLES_PER_PERIOD
                    ),
                ));
            }
        }
        if self.sample_period_s < self.dt_s {
            return Err(invalid(
                "sample_period_s",
                self.sample_period_s,
                format!("must be >= controller.dt_s = {} (one sample per tick at most)", self.dt_s),
            ));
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
                return Err(invalid(param, a0, format!("must be <= controller.esc.a_max = {}", e.a_max)));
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
        match (e.design, &e.homing) {
            (d, None) if d.is_homing() => {
                return Err(invalid("esc.homing", "none", "design = \"homing\" needs a [controller.esc.homing] table"));
            }
            (_, Some(h)) => {
                positive("esc.homing.speed_mps", h.speed_mps)?;
                positive("esc.homing.full_speed_grad", h.full_speed_grad)?;
                positive("esc.homing.reference_memory_s", h.reference_memory_s)?;
                non_negative("esc.homing.explore_speed_mps", h.explore_speed_mps)?;
                positive("esc.homing.snr_half", h.snr_half)?;
                non_negative("esc.homing.beta", h.beta)?;
                non_negative("esc.homing.found_amplitude", h.found_amplitude)?;
                non_negative("esc.homing.found_grad", h.found_grad)?;
                non_negative("esc.homing.found_hold_s", h.found_hold_s)?;
                positive("esc.homing.resume_window_s", h.resume_window_s)?;
                positive("esc.homing.resume_sigma", h.resume_sigma)?;
                non_negative("esc.homing.resume_min_change", h.resume_min_change)?;
                non_negative("esc.homing.noise_adapt_tau_s", h.noise_adapt_tau_s)?;
                if !(h.noise_prior.is_finite() && h.noise_prior >= 1.0) {
                    return Err(invalid(
                        "esc.homing.noise_prior",
                        h.noise_prior,
                        "must be >= 1 (a multiple of the model's noise, which is the floor)",
                    ));
                }
                non_negative("esc.homing.noise_prior_s", h.noise_prior_s)?;
                non_negative("esc.homing.reference_hold_s", h.reference_hold_s)?;
                non_negative("esc.homing.stall_radius_m", h.stall_radius_m)?;
                non_negative("esc.homing.stall_hold_s", h.stall_hold_s)?;
                non_negative("esc.homing.dither_yield", h.dither_yield)?;
                non_negative("esc.homing.found_ref_grad", h.found_ref_grad)?;
                if h.stall_radius_m > 0.0 && h.stall_hold_s <= 0.0 {
                    return Err(invalid(
                        "esc.homing.stall_hold_s",
                        h.stall_hold_s,
                        "the still finish (stall_radius_m > 0) needs stall_hold_s > 0",
                    ));
                }
            }
            (_, None) => {}
        }
        let g = &self.gekf;
        positive("gekf.p0", g.p0)?;
        non_negative("gekf.q", g.q)?;
        positive("gekf.r", g.r)?;
        if g.n_substeps == 0 {
            return Err(invalid("gekf.n_substeps", "0", "must be >= 1"));
        }
        positive("gekf.p_max", g.p_max)?;
        if g.p_max <= g.p0 {
            return Err(invalid("gekf.p_max", g.p_max, format!("must be > controller.gekf.p0 = {}", g.p0)));
        }
        if let Some(n) = &g.state_noise {
            positive("gekf.state_noise.p0_grad", n.p0_grad)?;
            positive("gekf.state_noise.p0_rate", n.p0_rate)?;
            positive("gekf.state_noise.p0_f", n.p0_f)?;
            non_negative("gekf.state_noise.q_grad_per_s", n.q_grad_per_s)?;
            non_negative("gekf.state_noise.q_grad_per_m", n.q_grad_per_m)?;
            non_negative("gekf.state_noise.q_grad_ref", n.q_grad_ref)?;
            non_negative("gekf.state_noise.q_rate_per_s", n.q_rate_per_s)?;
            non_negative("gekf.state_noise.q_f_per_s", n.q_f_per_s)?;
            non_negative("gekf.state_noise.noise_rel", n.noise_rel)?;
            non_negative("gekf.state_noise.noise_abs", n.noise_abs)?;
            for (param, v) in [("gekf.state_noise.p0_grad", n.p0_grad), ("gekf.state_noise.p0_f", n.p0_f)] {
                if v >= g.p_max {
                    return Err(invalid(param, v, format!("must be < controller.gekf.p_max = {}", g.p_max)));
                }
            }
        }
        let frac = positive("gekf.max_interval_fraction", g.max_interval_fraction)?;
        if frac > 0.5 {
            return Err(invalid(
                "gekf.max_interval_fraction",
                frac,
                "must be <= 0.5 (K = (2/sqrt w) sin(w dt/2) loses meaning beyond half a period)",
            ));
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
                homing: None,
            },
            gekf: GekfParams {
                model: MeasurementModel::Consistent,
                p0: 4.0,
                q: 0.05,
                r: 0.5,
                n_substeps: 10,
                p_max: 1e6,
                max_interval_fraction: 0.25,
                state_noise: None,
            },
        }
    }
}
