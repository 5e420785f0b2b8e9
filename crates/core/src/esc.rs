//! The planar single-integrator extremum seeking controller (seed eq. eg3esc):
//!
//! ```text
//! x' =  c Fx sqrt(w) sin(w t) + a_x sqrt(w) cos(w t)
//! y' = -c Fy sqrt(w) cos(w t) + a_y sqrt(w) sin(w t)
//! ```
//!
//! with the amplitudes constant (classic), adapted by `a' = -lam (a - alpha |grad_hat|)`
//! (GEKF), or decaying (`J = 0`). The output is the planar velocity of the sensor point; the
//! controller needs only the measurements and time, never the position.

use lightseek_config::InvalidValue;

use crate::filters::{HighPass, LowPass};
use crate::gekf::{DitherGains, Gekf, Observation, UpdateOutcome};
use crate::homing::{
    Approach, Finish, FinishEvent, NoiseScale, approach_velocity, dither_target, earned_speed, yield_dither,
};
use crate::params::{ControllerParams, Design, Objective};
use crate::stall::Stall;

/// One measurement of the objective, stamped on the controller's clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// When the value was measured, in seconds on the controller's time base.
    pub t_s: f64,
    /// The raw sensor value (before the objective transform).
    pub value: f64,
}

/// Flags describing one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TickFlags {
    /// The GEKF processed a new measurement this tick.
    pub gekf_updated: bool,
    /// Non-finite input or divergence: the filters were reset and the command is zero.
    pub fault: bool,
    /// The homing design stands at the source (command zero) and reports it found.
    pub found: bool,
}

/// The result of one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EscOutput {
    /// Commanded planar velocity of the sensor point.
    pub ux_mps: f64,
    /// Commanded planar velocity of the sensor point, y.
    pub uy_mps: f64,
    /// The objective after the transform (last valid measurement).
    pub f: f64,
    /// High-passed objective per channel.
    pub fx: f64,
    /// High-passed objective, y channel (x channel: `fx`).
    pub fy: f64,
    /// Dither amplitudes `[a_x, a_y]` after this tick.
    pub a: [f64; 2],
    /// GEKF gradient estimate of the objective.
    pub grad_hat: [f64; 2],
    /// Amplitude targets `alpha |grad_hat|`.
    pub j: [f64; 2],
    /// What happened this tick.
    pub flags: TickFlags,
}

/// A gradient for the homing approach other than the controller's own estimate: the fleet's
/// fused estimate (docs/derivation.md section 8). It steers the approach (direction, speed,
/// confidence, the slow-down reference and the near latch) only; the filter, the dither's
/// adaptation and the finish keep the controller's own estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assist {
    /// The gradient, objective units per metre, controller frame.
    pub grad: [f64; 2],
    /// Its covariance.
    pub cov: [[f64; 2]; 2],
}

/// What one measurement did to the estimator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeasureOutcome {
    /// The GEKF processed it.
    pub gekf_updated: bool,
}

/// A measurement that faulted the estimator (non-finite, divergence): its filters were reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the estimator faulted: its filters were reset")]
pub struct EscFault;

/// Counters a supervisor reports.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EscCounters {
    /// Ticks run.
    pub ticks: u64,
    /// Measurements accepted.
    pub measurements: u64,
    /// Non-finite measurements or times that were refused.
    pub rejected_inputs: u64,
    /// Filter resets (GEKF divergence, non-finite state, rejected input).
    pub filter_resets: u64,
    /// Intervals too long for the GEKF's first-order model.
    pub gaps: u64,
    /// Repeated or out-of-order measurements that were ignored.
    pub ignored: u64,
}

/// The controller.
#[derive(Debug, Clone)]
pub struct Esc {
    params: ControllerParams,
    sqrt_omega: f64,
    /// `exp(-lam dt)` per axis, computed once.
    adapt_decay: [f64; 2],
    a: [f64; 2],
    hpf: [HighPass; 2],
    grad_lpf: [LowPass; 2],
    gekf: Gekf,
    /// Last valid transformed objective and when it was measured.
    last: Option<(f64, f64)>,
    grad_hat: [f64; 2],
    j: [f64; 2],
    /// The homing design's finish; `None` for the other designs.
    finish: Option<Finish>,
    approach: Approach,
    /// The homing design's measured noise against the configured model.
    noise: NoiseScale,
    /// The homing design's still finish: the sensor point's recent path.
    stall: Stall,
    counters: EscCounters,
}

impl Esc {
    /// Builds the controller; invalid parameters are refused with the rule they broke.
    pub fn new(params: ControllerParams) -> Result<Self, InvalidValue> {
        params.validate()?;
        let e = &params.esc;
        Ok(Esc {
            sqrt_omega: e.omega_radps.sqrt(),
            adapt_decay: [(-e.lambda_per_s[0] * params.dt_s).exp(), (-e.lambda_per_s[1] * params.dt_s).exp()],
            a: e.a0,
            hpf: [
                HighPass::new(e.hpf.h_radps[0], e.hpf.init, params.dt_s),
                HighPass::new(e.hpf.h_radps[1], e.hpf.init, params.dt_s),
            ],
            grad_lpf: [LowPass::new(e.grad_lpf_tau_s), LowPass::new(e.grad_lpf_tau_s)],
            gekf: Gekf::new(params.gekf, e.omega_radps, e.c),
            last: None,
            grad_hat: [0.0; 2],
            j: [0.0; 2],
            finish: match (e.design, e.homing) {
                (d, Some(h)) if d.is_homing() => Some(Finish::new(h)),
                _ => None,
            },
            approach: Approach::default(),
            noise: match e.homing {
                Some(h) if e.design.is_homing() && h.noise_adapt_tau_s > 0.0 => NoiseScale::new(&h),
                _ => NoiseScale::default(),
            },
            stall: Stall::default(),
            counters: EscCounters::default(),
            params,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Counters so far, the GEKF's own resets included.
    pub fn counters(&self) -> EscCounters {
        let mut c = self.counters;
        c.filter_resets += u64::from(self.gekf.resets());
        c
    }

    /// The filter, for inspection.
    pub fn gekf(&self) -> &Gekf {
        &self.gekf
    }

    /// The gradient estimate the homing design steers by (the filter's, low-passed), zero
    /// before the first update.
    pub fn gradient(&self) -> [f64; 2] {
        self.grad_hat
    }

    /// Current amplitudes.
    pub fn amplitudes(&self) -> [f64; 2] {
        self.a
    }

    /// Forgets filter state (HPF, GEKF, gradient low-pass) but keeps the amplitudes: a fresh
    /// estimate starts from the next measurement without re-exciting a converged dither.
    pub fn reset_filters(&mut self) {
        self.hpf.iter_mut().for_each(HighPass::reset);
        self.grad_lpf.iter_mut().for_each(LowPass::reset);
        self.gekf.reset();
        self.last = None;
        self.grad_hat = [0.0; 2];
        self.j = [0.0; 2];
        if let Some(finish) = &mut self.finish {
            finish.reset();
        }
        self.stall.reset();
    }

    /// The homing design's gradient: the estimate, or zero for its ablation.
    fn gradient_used(&self) -> [f64; 2] {
        if self.params.esc.design == Design::HomingJ0 { [0.0; 2] } else { self.grad_hat }
    }

    /// How much noisier the objective measured than the configured model says (>= 1; 1
    /// when the homing design's `noise_adapt_tau_s` is 0).
    pub fn noise_scale(&self) -> f64 {
        self.noise.scale()
    }

    /// The homing design's approach state: its slow-down reference and near latch.
    pub fn approach(&self) -> &Approach {
        &self.approach
    }

    /// True while the homing design stands at the source it found.
    pub fn is_found(&self) -> bool {
        self.finish.as_ref().is_some_and(Finish::is_found)
    }

    /// The variance the sensor's noise model (`gekf.state_noise`) gives the objective of a
    /// raw `value`: `noise_rel^2 + (noise_abs / value)^2` for the log objective (first order),
    /// `(noise_rel value)^2 + noise_abs^2` for the linear one; 0 without a model.
    fn objective_variance(&self, value: f64) -> f64 {
        let Some(n) = self.params.gekf.state_noise else { return 0.0 };
        match self.params.esc.objective {
            Objective::Linear => (n.noise_rel * value).powi(2) + n.noise_abs.powi(2),
            Objective::Log { floor } => n.noise_rel.powi(2) + (n.noise_abs / value.max(floor)).powi(2),
        }
    }

    /// Feeds one measurement to the estimator at its own time stamp, between ticks: a tick
    /// that received several samples measures each in order, then steps once. An `Err` is a
    /// fault (non-finite input, filter divergence): the filters were reset and the tick that
    /// follows must command zero.
    pub fn measure(&mut self, m: Measurement) -> Result<MeasureOutcome, EscFault> {
        self.measure_at(m, None)
    }

    /// [`Esc::measure`] with where the sensor point was at `m.t_s` (from the wheel encoders),
    /// which the displacement model differences instead of the commanded dither.
    pub fn measure_at(&mut self, m: Measurement, point: Option<[f64; 2]>) -> Result<MeasureOutcome, EscFault> {
        if !(m.value.is_finite() && m.t_s.is_finite()) {
            self.counters.rejected_inputs += 1;
            self.reset_filters();
            self.counters.filter_resets += 1;
            return Err(EscFault);
        }
        self.counters.measurements += 1;
        let f = self.params.esc.objective.apply(m.value);
        // Bring the HPFs up to the measurement so the gains at t1 are the ones in force.
        let (fx, fy) = self.filter(f);
        let e = &self.params.esc;
        let gains = DitherGains { c_fx: e.c * fx, c_fy: e.c * fy, a_x: self.a[0], a_y: self.a[1] };
        let mut outcome = MeasureOutcome::default();
        let mut extra_var = self.objective_variance(m.value);
        if let Some(h) = e.homing.filter(|h| e.design.is_homing() && h.noise_adapt_tau_s > 0.0) {
            let model_var = self.params.gekf.r + extra_var;
            // Successive samples only: a gap or a reset says nothing about the noise.
            if let Some((fp, tp)) = self.last
                && m.t_s > tp
                && m.t_s - tp <= 2.0 * self.params.sample_period_s
                && model_var > 0.0
            {
                let d = f - fp;
                self.noise.update(d * d / (2.0 * model_var), m.t_s - tp, h.noise_adapt_tau_s);
            }
            let scale = self.noise.scale();
            if scale > 1.0 {
                extra_var = scale * model_var - self.params.gekf.r;
            }
        }
        let update = if point.is_none() && extra_var == 0.0 {
            self.gekf.update(m.t_s, f, gains)
        } else {
            self.gekf.observe(Observation { t_s: m.t_s, y: f, gains, point, extra_var })
        };
        match update {
            UpdateOutcome::Updated => {
                outcome.gekf_updated = true;
                let g = self.gekf.gradient();
                let dt_s = self.last.map_or(0.0, |(_, t)| m.t_s - t);
                self.grad_hat = [self.grad_lpf[0].step(g[0], dt_s), self.grad_lpf[1].step(g[1], dt_s)];
                self.j = match e.homing.filter(|_| e.design.is_homing()) {
                    Some(h) => {
                        let cov = self.gekf.gradient_covariance();
                        let g = if e.design == Design::HomingJ0 { [0.0; 2] } else { self.grad_hat };
                        let j = [
                            dither_target(e.alpha[0], h.beta, g[0], cov[0][0]),
                            dither_target(e.alpha[1], h.beta, g[1], cov[1][1]),
                        ];
                        // Far from the lamp the dither keeps its initial amplitude.
                        if self.approach.is_near() { j } else { [j[0].max(e.a0[0]), j[1].max(e.a0[1])] }
                    }
                    None => [e.alpha[0] * self.grad_hat[0].abs(), e.alpha[1] * self.grad_hat[1].abs()],
                };
            }
            UpdateOutcome::Reset => {
                self.reset_filters();
                return Err(EscFault);
            }
            UpdateOutcome::Gap => self.counters.gaps += 1,
            UpdateOutcome::Ignored => self.counters.ignored += 1,
            UpdateOutcome::Anchored => {}
        }
        self.last = Some((f, m.t_s));
        if let Some(h) = self.params.esc.homing.filter(|h| self.params.esc.design.is_homing() && h.stall_radius_m > 0.0)
        {
            match point {
                Some(pt) if self.approach.is_near() => self.stall.update(&h, m.t_s, pt),
                _ => self.stall.reset(),
            }
        }
        let var_f = self.params.gekf.r + extra_var;
        if let Some(finish) = &mut self.finish
            && finish.on_measurement(m.t_s, m.value, f, var_f) == FinishEvent::Resume
        {
            // The light changed at the source it had found: seek again with a fresh estimate
            // (the old one describes where the lamp was) and the initial dither.
            self.a = self.params.esc.a0;
            self.approach.reset();
            self.reset_filters();
            self.last = Some((f, m.t_s));
        }
        Ok(outcome)
    }

    /// One control tick starting at `t_s`, optionally with a new measurement (shorthand for
    /// [`Esc::measure`] then [`Esc::advance`]). The command is meant to be held for `dt_s`; the
    /// dither is evaluated at the middle of the tick so the held value integrates like the
    /// continuous law.
    pub fn step(&mut self, t_s: f64, sample: Option<Measurement>) -> EscOutput {
        let mut flags = TickFlags::default();
        if let Some(m) = sample {
            match self.measure(m) {
                Ok(o) => flags.gekf_updated = o.gekf_updated,
                Err(EscFault) => return self.fault_tick(),
            }
        }
        self.advance(t_s, flags)
    }

    /// The tick itself after its measurements: filters, adaptation and the dither at `t_s`.
    /// `flags` carries what the tick's measurements did into its output.
    pub fn advance(&mut self, t_s: f64, flags: TickFlags) -> EscOutput {
        self.advance_with(t_s, flags, None)
    }

    /// [`Esc::advance`] with the homing approach steered by `assist` instead of the own
    /// estimate (`None`: exactly [`Esc::advance`]).
    pub fn advance_with(&mut self, t_s: f64, flags: TickFlags, assist: Option<&Assist>) -> EscOutput {
        self.counters.ticks += 1;
        if !t_s.is_finite() {
            return self.fault();
        }
        let Some((f, _)) = self.last else {
            return EscOutput { a: self.a, flags, ..EscOutput::default() };
        };
        let (fx, fy) = self.filter_step(f);
        let mut flags = flags;
        let g = self.gradient_used();
        let still = self.stall.is_still();
        let reference = self.approach.reference_grad();
        if let Some(finish) = &mut self.finish
            && (finish.is_found()
                || finish.on_tick_with(t_s, self.a, g, &self.gekf.gradient_covariance(), still, reference))
        {
            // Found: stand still, the dither and its adaptation frozen where they died out.
            flags.found = true;
            return EscOutput {
                f,
                fx,
                fy,
                a: self.a,
                grad_hat: self.grad_hat,
                j: self.j,
                flags,
                ..EscOutput::default()
            };
        }
        self.adapt();

        let e = &self.params.esc;
        let tm = t_s + 0.5 * self.params.dt_s;
        let (s, co) = (e.omega_radps * tm).sin_cos();
        let w = self.sqrt_omega;
        let mut ux = e.c * fx * w * s + self.a[0] * w * co;
        let mut uy = -e.c * fy * w * co + self.a[1] * w * s;
        if let Some(h) = e.homing.filter(|_| e.design.is_homing()) {
            let (g, cov) = match assist {
                Some(a) if e.design != Design::HomingJ0 => (a.grad, a.cov),
                _ => (g, self.gekf.gradient_covariance()),
            };
            self.approach.update(&h, g, &cov, self.params.dt_s);
            let earned = earned_speed(&h, g, &cov, &self.approach);
            let v = approach_velocity(&h, g, earned, &self.approach);
            [ux, uy] = yield_dither(&h, [ux, uy], v, earned);
            ux += v[0];
            uy += v[1];
        }
        if !(ux.is_finite() && uy.is_finite()) {
            self.reset_filters();
            self.counters.filter_resets += 1;
            return self.fault_after_reset();
        }
        EscOutput { ux_mps: ux, uy_mps: uy, f, fx, fy, a: self.a, grad_hat: self.grad_hat, j: self.j, flags }
    }

    /// The tick after a measurement faulted (filters already reset): zero command,
    /// amplitudes kept.
    pub fn fault_tick(&mut self) -> EscOutput {
        self.counters.ticks += 1;
        self.fault_after_reset()
    }

    /// HPF outputs for `f` at the current filter state (no time advance).
    fn filter(&self, f: f64) -> (f64, f64) {
        if self.params.esc.hpf.enabled { (self.hpf[0].output(f), self.hpf[1].output(f)) } else { (f, f) }
    }

    fn filter_step(&mut self, f: f64) -> (f64, f64) {
        if self.params.esc.hpf.enabled { (self.hpf[0].step(f), self.hpf[1].step(f)) } else { (f, f) }
    }

    /// Exact solution of `a' = -lam (a - J)` for `J` held over the tick.
    fn adapt(&mut self) {
        let e = &self.params.esc;
        for i in 0..2 {
            let target = match e.design {
                Design::Classic => continue,
                Design::Gekf | Design::Homing | Design::HomingJ0 => self.j[i],
                Design::Decay => 0.0,
            };
            self.a[i] = (target + (self.a[i] - target) * self.adapt_decay[i]).clamp(0.0, e.a_max);
        }
    }

    fn fault(&mut self) -> EscOutput {
        self.reset_filters();
        self.counters.filter_resets += 1;
        self.fault_after_reset()
    }

    fn fault_after_reset(&self) -> EscOutput {
        EscOutput {
            a: self.a,
            flags: TickFlags { gekf_updated: false, fault: true, found: false },
            ..EscOutput::default()
        }
    }
}
