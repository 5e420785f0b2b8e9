//! The homing design's two additions to the seed's law (docs/derivation.md section 7): the
//! approach, a bounded velocity along the estimated gradient scaled by the filter's
//! confidence, and the finish, which stops the robot at the source and resumes seeking when
//! the light changes beyond its noise.

use crate::params::HomingParams;

/// Mean variance of the two gradient components, (obj/m)^2.
fn mean_variance(cov: &[[f64; 2]; 2]) -> f64 {
    0.5 * (cov[0][0] + cov[1][1])
}

/// How far the filter can be trusted: `snr^2 / (snr^2 + snr_half^2)` with
/// `snr = abs(grad_hat) / sigma`; 0 for a zero or unknown estimate.
pub fn confidence(p: &HomingParams, grad: [f64; 2], cov: &[[f64; 2]; 2]) -> f64 {
    let mag2 = grad[0] * grad[0] + grad[1] * grad[1];
    let var = mean_variance(cov);
    if !(mag2 > 0.0 && var.is_finite()) {
        return 0.0;
    }
    if var <= 0.0 {
        return 1.0;
    }
    let snr2 = mag2 / var;
    snr2 / (snr2 + p.snr_half * p.snr_half)
}

/// The approach velocity of the sensor point: along `grad`, at the [`earned_speed`]
/// `earned_mps` (`speed_mps` times the confidence, proportional to the gradient below the
/// largest met on the way, [`Approach`], so it slows into the source where the gradient
/// vanishes).
///
/// Until the approach has met a gradient of `full_speed_grad` (`near` false: far from the lamp,
/// where its gradient is weak against the noise) it moves at least at `explore_speed_mps`:
/// a straight run measures the gradient along it far better than the dither's few
/// centimetres, and the estimate turns the run towards the lamp as it learns.
pub fn approach_velocity(p: &HomingParams, grad: [f64; 2], earned_mps: f64, approach: &Approach) -> [f64; 2] {
    let mag = grad[0].hypot(grad[1]);
    if !(mag > 0.0 && mag.is_finite()) {
        return [0.0, 0.0];
    }
    let mut speed = earned_mps;
    if !approach.near {
        speed = speed.max(p.explore_speed_mps);
    }
    [speed * grad[0] / mag, speed * grad[1] / mag]
}

/// The approach's speed as the estimate earns it, m/s: `speed_mps` times the confidence,
/// proportional to the gradient below the reference; without the exploring floor.
pub fn earned_speed(p: &HomingParams, grad: [f64; 2], cov: &[[f64; 2]; 2], approach: &Approach) -> f64 {
    let mag = grad[0].hypot(grad[1]);
    if !(mag > 0.0 && mag.is_finite()) {
        return 0.0;
    }
    let reference = approach.reference_grad.max(p.full_speed_grad);
    p.speed_mps * confidence(p, grad, cov) * (mag / reference).min(1.0)
}

/// The dither `d` with its component against the approach's direction `v` scaled by
/// `clamp(1 - dither_yield earned / speed_mps, 0, 1)` (`HomingParams::dither_yield`), with
/// `earned` the approach's [`earned_speed`]: where a confident estimate drives the robot, the
/// drive measures the gradient along the approach, and the dither's backward half only takes
/// the wheels' share from it. The exploring floor earns nothing (there the dither measures a
/// weak gradient), and the sideways part and the forward half are untouched.
pub fn yield_dither(p: &HomingParams, d: [f64; 2], v: [f64; 2], earned_mps: f64) -> [f64; 2] {
    let speed = v[0].hypot(v[1]);
    if !(p.dither_yield > 0.0 && speed > 0.0 && speed.is_finite() && earned_mps > 0.0) {
        return d;
    }
    let (vx, vy) = (v[0] / speed, v[1] / speed);
    let along = d[0] * vx + d[1] * vy;
    if along >= 0.0 {
        return d;
    }
    let cut = (p.dither_yield * earned_mps / p.speed_mps).clamp(0.0, 1.0) * along;
    [d[0] - cut * vx, d[1] - cut * vy]
}

/// The gradient the approach slows against: the largest lower confidence bound
/// `abs(grad_hat) - 2 sigma` met so far that has held for `reference_hold_s`, forgotten with
/// time constant `reference_memory_s`. On the way in the gradient of a lamp's log-intensity
/// grows up to about `1 / height` at one lamp height from it and falls to zero at the source,
/// so the approach runs at full speed until there and then slows in proportion to the
/// distance left, whatever the lamp's height. A bound that has held, not a single tick's:
/// one noisy sample can lift the estimate for a moment, and the reference and the near latch
/// last (docs/derivation.md section 7).
#[derive(Debug, Clone, Copy)]
pub struct Approach {
    reference_grad: f64,
    /// A held bound of at least `full_speed_grad` has been met since the start or the last
    /// reset: the lamp is near, exploring is over and the dither may die out.
    near: bool,
    /// The lowest bound of the block in progress and how long it has run.
    block_min: f64,
    block_s: f64,
    /// The lowest bound of the last whole block (`-inf` before one has ended).
    prev_block_min: f64,
}

impl Default for Approach {
    fn default() -> Self {
        Approach {
            reference_grad: 0.0,
            near: false,
            block_min: f64::INFINITY,
            block_s: 0.0,
            prev_block_min: f64::NEG_INFINITY,
        }
    }
}

impl Approach {
    /// The current reference gradient, obj/m.
    pub fn reference_grad(&self) -> f64 {
        self.reference_grad
    }

    /// True once a held gradient of `full_speed_grad` was met (until [`Approach::reset`]).
    pub fn is_near(&self) -> bool {
        self.near
    }

    /// Takes one tick of `dt_s` into account.
    pub fn update(&mut self, p: &HomingParams, grad: [f64; 2], cov: &[[f64; 2]; 2], dt_s: f64) {
        let bound = grad[0].hypot(grad[1]) - 2.0 * mean_variance(cov).max(0.0).sqrt();
        // A non-finite bound holds nothing up.
        let bound = if bound.is_finite() { bound } else { f64::NEG_INFINITY };
        let held = if p.reference_hold_s > 0.0 {
            self.block_min = self.block_min.min(bound);
            self.block_s += dt_s;
            // The minimum over the last whole block and the one in progress: a window of
            // `reference_hold_s` to twice that, so only a bound that held for the hold counts.
            let held = self.prev_block_min.min(self.block_min);
            if self.block_s >= p.reference_hold_s {
                self.prev_block_min = self.block_min;
                self.block_min = f64::INFINITY;
                self.block_s = 0.0;
            }
            held
        } else {
            bound
        };
        let forgotten = self.reference_grad * (-dt_s / p.reference_memory_s).exp();
        self.reference_grad = forgotten.max(held);
        self.near |= self.reference_grad >= p.full_speed_grad;
    }

    /// Forgets the reference and the lamp's nearness (a resume: the lamp moved).
    pub fn reset(&mut self) {
        *self = Approach::default();
    }
}

/// The objective's noise as measured, against the configured model: a time-weighted mean of
/// `d^2 / (2 var_model)` over successive samples' differences `d` (the motion between two
/// samples 20 ms apart changes the objective far less than the noise), exponentially weighted
/// over `noise_adapt_tau_s` once that much has been seen. With `noise_prior_s > 0` it starts
/// at `noise_prior^2` weighed as `noise_prior_s` of samples: before the sensor has been
/// measured the estimator assumes the worst noise it is meant for. With `noise_prior_s = 0`
/// (the rule before issue 25, which old configs and recordings keep) it is the model until
/// [`NOISE_MIN_SAMPLES`] differences have come, then their plain mean.
#[derive(Debug, Clone, Copy)]
pub struct NoiseScale {
    ratio: f64,
    /// Seconds of weight behind `ratio`, the prior's included.
    weight_s: f64,
    /// Differences seen (the rule without a prior counts them).
    n: u32,
    prior: bool,
}

/// Without a prior: differences before the measured ratio is used.
pub const NOISE_MIN_SAMPLES: u32 = 25;

impl Default for NoiseScale {
    /// No prior: the model until measured.
    fn default() -> Self {
        NoiseScale { ratio: 0.0, weight_s: 0.0, n: 0, prior: false }
    }
}

impl NoiseScale {
    /// The homing design's start: `noise_prior^2` weighed as `noise_prior_s` (none if 0).
    pub fn new(p: &HomingParams) -> Self {
        if p.noise_prior_s > 0.0 {
            NoiseScale { ratio: p.noise_prior * p.noise_prior, weight_s: p.noise_prior_s, n: 0, prior: true }
        } else {
            NoiseScale::default()
        }
    }

    /// One difference's `d^2 / (2 var_model)`, `dt_s` after the previous one.
    pub fn update(&mut self, ratio: f64, dt_s: f64, tau_s: f64) {
        if !ratio.is_finite() {
            return;
        }
        self.n = self.n.saturating_add(1);
        let w = if self.prior {
            if !(dt_s.is_finite() && dt_s > 0.0) {
                return;
            }
            self.weight_s = (self.weight_s + dt_s).min(tau_s.max(dt_s));
            (dt_s / self.weight_s).min(1.0)
        } else {
            (1.0 / f64::from(self.n)).max((dt_s / tau_s).min(1.0))
        };
        self.ratio += w * (ratio - self.ratio);
    }

    /// The factor on the model's variance: the measured ratio, never below 1 (the model is
    /// the floor: the estimator never gets more confident than configured).
    pub fn scale(&self) -> f64 {
        if !self.prior && self.n < NOISE_MIN_SAMPLES { 1.0 } else { self.ratio.max(1.0) }
    }
}

/// The dither target of one component: the seed's `alpha abs(grad)` plus `beta sigma`, so an
/// uncertain estimate keeps the dither that makes it certain.
pub fn dither_target(alpha: f64, beta: f64, grad: f64, var: f64) -> f64 {
    alpha * grad.abs() + beta * var.max(0.0).sqrt()
}

#[derive(Debug, Clone, Copy)]
enum State {
    Seeking {
        /// Since when the found conditions hold.
        ok_since_s: Option<f64>,
    },
    Found {
        /// Mean objective of the first block after stopping.
        reference: Option<f64>,
        block_start_s: Option<f64>,
        block_sum: f64,
        block_var_sum: f64,
        block_n: u32,
    },
}

/// What a measurement did to the finish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FinishEvent {
    /// Nothing changed.
    None,
    /// The light changed while found: seeking resumes.
    Resume,
}

/// The finish: seeking until the dither has died out and the gradient is known to be small
/// for `found_hold_s`, then found (stand still) until a block mean of the objective moves away
/// from the reference by more than its noise.
#[derive(Debug, Clone, Copy)]
pub struct Finish {
    p: HomingParams,
    state: State,
    /// The raw value of the previous measurement and when it last changed: a sensor that
    /// repeats itself bit for bit (frozen) cannot make the robot find anything.
    last_value_bits: Option<u64>,
    changed_at_s: Option<f64>,
}

impl Finish {
    /// Seeking, nothing observed yet.
    pub fn new(p: HomingParams) -> Self {
        Finish { p, state: State::Seeking { ok_since_s: None }, last_value_bits: None, changed_at_s: None }
    }

    /// True while the robot stands at the source.
    pub fn is_found(&self) -> bool {
        matches!(self.state, State::Found { .. })
    }

    /// Back to seeking (a filter reset, stale input, or a resume).
    pub fn reset(&mut self) {
        self.state = State::Seeking { ok_since_s: None };
        self.last_value_bits = None;
        self.changed_at_s = None;
    }

    /// One measurement: the raw value (to see it change), the objective and its variance.
    pub fn on_measurement(&mut self, t_s: f64, value: f64, f: f64, var_f: f64) -> FinishEvent {
        // The first value is no change: a sensor frozen from its first sample stays unproven.
        if self.last_value_bits.is_some_and(|b| b != value.to_bits()) {
            self.changed_at_s = Some(t_s);
        }
        self.last_value_bits = Some(value.to_bits());
        let p = self.p;
        let State::Found { reference, block_start_s, block_sum, block_var_sum, block_n } = &mut self.state else {
            return FinishEvent::None;
        };
        let start = *block_start_s.get_or_insert(t_s);
        *block_sum += f;
        *block_var_sum += var_f.max(0.0);
        *block_n += 1;
        if t_s - start < p.resume_window_s {
            return FinishEvent::None;
        }
        let n = f64::from(*block_n);
        let mean = *block_sum / n;
        // Standard deviation of the mean of n independent samples of the mean variance.
        let sigma_mean = (*block_var_sum / n / n).sqrt();
        (*block_start_s, *block_sum, *block_var_sum, *block_n) = (None, 0.0, 0.0, 0);
        match reference {
            None => {
                *reference = Some(mean);
                FinishEvent::None
            }
            Some(r) => {
                let threshold = p.resume_min_change.max(p.resume_sigma * sigma_mean);
                if (mean - *r).abs() > threshold {
                    self.reset();
                    FinishEvent::Resume
                } else {
                    FinishEvent::None
                }
            }
        }
    }

    /// One tick while seeking without the still finish or a reference: see
    /// [`Finish::on_tick_with`].
    pub fn on_tick(&mut self, t_s: f64, a: [f64; 2], grad: [f64; 2], cov: &[[f64; 2]; 2]) -> bool {
        self.on_tick_with(t_s, a, grad, cov, false, f64::INFINITY)
    }

    /// The gradient below which the finish may pass: `found_grad`, scaled by
    /// `(reference_grad / found_ref_grad)^2` below `found_ref_grad` when that is set (near the
    /// source the gradient of a lamp at height `h` grows as `r / h^2`, and the largest gradient
    /// met as `1 / h`; docs/derivation.md section 7).
    pub fn small_grad(p: &HomingParams, reference_grad: f64) -> f64 {
        if p.found_ref_grad > 0.0 {
            let k = (reference_grad.max(0.0) / p.found_ref_grad).min(1.0);
            p.found_grad * k * k
        } else {
            p.found_grad
        }
    }

    /// One tick while seeking: are the dither `a` died out and the gradient known to be below
    /// [`Finish::small_grad`] of the approach's `reference_grad`, and has the value changed
    /// within the hold? Or (the still finish) has the sensor point stayed put (`still`, from
    /// `crate::stall::Stall`) with the value changing within the last `found_hold_s`? Returns
    /// true once found.
    pub fn on_tick_with(
        &mut self,
        t_s: f64,
        a: [f64; 2],
        grad: [f64; 2],
        cov: &[[f64; 2]; 2],
        still: bool,
        reference_grad: f64,
    ) -> bool {
        let p = self.p;
        let State::Seeking { ok_since_s } = &mut self.state else { return true };
        let sigma = mean_variance(cov).max(0.0).sqrt();
        let mag = grad[0].hypot(grad[1]);
        let live_within = |from_s: f64| self.changed_at_s.is_some_and(|c| c >= from_s);
        if still && live_within(t_s - p.found_hold_s) {
            self.state =
                State::Found { reference: None, block_start_s: None, block_sum: 0.0, block_var_sum: 0.0, block_n: 0 };
            return true;
        }
        let small = mag + 2.0 * sigma < Finish::small_grad(&p, reference_grad);
        let died = a[0] <= p.found_amplitude && a[1] <= p.found_amplitude;
        if !(small && died) {
            *ok_since_s = None;
            return false;
        }
        let since = *ok_since_s.get_or_insert(t_s);
        // The value must have changed within the hold itself.
        if t_s - since >= p.found_hold_s && live_within(since) {
            self.state =
                State::Found { reference: None, block_start_s: None, block_sum: 0.0, block_var_sum: 0.0, block_n: 0 };
            return true;
        }
        false
    }
}
