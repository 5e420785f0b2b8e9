//! Geometric-based Extended Kalman Filter (seed Algorithm 1): estimates the gradient of the
//! objective from consecutive measurements and the dither that moved the sensor between them.
//!
//! State `X = [K/2 fx, K/2 fy, d/dt X1, d/dt X2, f(t1)]`, constant-velocity propagation,
//! scalar measurement update, then `X5` is carried forward to `f(t2)`. The derivation of the
//! measurement model is in docs/derivation.md.

use nalgebra::{SMatrix, SVector};

use crate::params::{GekfParams, MeasurementModel, StateNoise};

type Vec5 = SVector<f64, 5>;
type Mat5 = SMatrix<f64, 5, 5>;

/// What multiplied the dither at the start of an interval: `c Fx`, `c Fy`, `a_x`, `a_y`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DitherGains {
    /// `c Fx`: the c-term gain of the x channel.
    pub c_fx: f64,
    /// `c Fy`: the c-term gain of the y channel.
    pub c_fy: f64,
    /// Dither amplitude of the x channel.
    pub a_x: f64,
    /// Dither amplitude of the y channel.
    pub a_y: f64,
}

/// What one call to [`Gekf::update`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpdateOutcome {
    /// The first measurement (or the first after a reset or gap): the filter anchored on it.
    Anchored,
    /// A full predict + update + carry-forward.
    Updated,
    /// The interval was not positive (a repeated or out-of-order sample): ignored.
    Ignored,
    /// The interval was too long for the first-order model: re-anchored without updating.
    Gap,
    /// A non-finite value or a covariance blow-up: the filter was reset to its initial state.
    Reset,
}

/// One sample as the filter takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// When it was measured.
    pub t_s: f64,
    /// The objective.
    pub y: f64,
    /// The dither gains in force from `t_s` on (the "values at t1" of the next interval).
    pub gains: DitherGains,
    /// Where the sensor point was at `t_s` (encoder odometry), for the displacement model.
    pub point: Option<[f64; 2]>,
    /// Measurement variance on top of `r` for this sample (from the sensor's noise model).
    pub extra_var: f64,
}

#[derive(Debug, Clone, Copy)]
struct Anchor {
    t_s: f64,
    gains: DitherGains,
    point: Option<[f64; 2]>,
}

/// The filter.
#[derive(Debug, Clone)]
pub struct Gekf {
    params: GekfParams,
    omega_radps: f64,
    c: f64,
    x: Vec5,
    p: Mat5,
    /// K of the interval the state is currently scaled for.
    k: Option<f64>,
    anchor: Option<Anchor>,
    /// The sensor point low-passed over one dither period: the centre of the dither's
    /// excursion, whose motion (not the dither's own back and forth) is what takes the sensor
    /// to where the gradient differs.
    centre: Option<[f64; 2]>,
    /// The largest `(|g| - 2 sqrt(tr P_g))^2` since the last reset: once the filter has been
    /// sure of a strong gradient (near a lamp, where the field curves fast) the per-metre
    /// noise stays at its full intensity.
    peak_g2: f64,
    resets: u32,
}

/// With [`StateNoise::q_grad_ref`]: the per-metre noise is full for good (until a reset) once
/// the gradient's lower bound `|g| - 2 sqrt(tr P_g)` has reached `q_grad_ref` over this ratio.
pub const FULL_NOISE_BOUND_RATIO: f64 = 3.0;

/// `K = (2/sqrt w) sin(w dt/2)`: the integral of `sqrt(w) sin` (or cos) over an interval of
/// length dt is `K` times the dither at the interval's midpoint.
pub fn interval_gain(omega_radps: f64, dt_s: f64) -> f64 {
    2.0 / omega_radps.sqrt() * (0.5 * omega_radps * dt_s).sin()
}

impl Gekf {
    /// A filter in its initial state (`P = p0 I`), for dither frequency `omega_radps` and gain `c`.
    pub fn new(params: GekfParams, omega_radps: f64, c: f64) -> Self {
        Gekf {
            params,
            omega_radps,
            c,
            x: Vec5::zeros(),
            p: initial_covariance(&params),
            k: None,
            anchor: None,
            centre: None,
            peak_g2: 0.0,
            resets: 0,
        }
    }

    /// Back to the initial state (the reset counter survives).
    pub fn reset(&mut self) {
        self.x = Vec5::zeros();
        self.p = initial_covariance(&self.params);
        self.k = None;
        self.anchor = None;
        self.centre = None;
        self.peak_g2 = 0.0;
    }

    /// Number of resets caused by non-finite values or divergence.
    pub fn resets(&self) -> u32 {
        self.resets
    }

    /// The gradient estimate `2 X[0..2] / K` (`X[0..2]` itself in the state's units), zero
    /// before the first update.
    pub fn gradient(&self) -> [f64; 2] {
        match self.k {
            _ if self.params.state_noise.is_some() => [self.x[0], self.x[1]],
            Some(k) if k != 0.0 => [2.0 * self.x[0] / k, 2.0 * self.x[1] / k],
            _ => [0.0, 0.0],
        }
    }

    /// The covariance of [`Gekf::gradient`], `[[var_x, cov], [cov, var_y]]` in (obj/m)^2; the
    /// prior's until the first update.
    pub fn gradient_covariance(&self) -> [[f64; 2]; 2] {
        let scale = match self.k {
            _ if self.params.state_noise.is_some() => 1.0,
            Some(k) if k != 0.0 => (2.0 / k).powi(2),
            _ => f64::INFINITY,
        };
        let p = &self.p;
        [[scale * p[(0, 0)], scale * p[(0, 1)]], [scale * p[(1, 0)], scale * p[(1, 1)]]]
    }

    /// The filter's estimate of the objective at the last measurement.
    pub fn objective(&self) -> f64 {
        self.x[4]
    }

    /// The state `X = [K/2 fx, K/2 fy, d/dt X1, d/dt X2, f(t1)]` (with `state_noise`: the
    /// gradient itself in place of `K/2` times it).
    pub fn state(&self) -> &Vec5 {
        &self.x
    }

    /// The covariance `P`.
    pub fn covariance(&self) -> &Mat5 {
        &self.p
    }

    /// Processes the measurement `y` taken at `t_s`. `gains` are the dither gains in force
    /// from `t_s` on; they become the "values at t1" of the next interval.
    pub fn update(&mut self, t_s: f64, y: f64, gains: DitherGains) -> UpdateOutcome {
        self.observe(Observation { t_s, y, gains, point: None, extra_var: 0.0 })
    }

    /// [`Gekf::update`] with the sensor point's measured position and the sample's own extra
    /// measurement variance.
    pub fn observe(&mut self, obs: Observation) -> UpdateOutcome {
        let Observation { t_s, y, gains, point, extra_var } = obs;
        let point_finite = point.is_none_or(|p| p[0].is_finite() && p[1].is_finite());
        if !(t_s.is_finite() && y.is_finite() && gains_finite(&gains) && point_finite && extra_var.is_finite()) {
            return self.fail();
        }
        let Some(anchor) = self.anchor else {
            self.x[4] = y;
            self.anchor = Some(Anchor { t_s, gains, point });
            return UpdateOutcome::Anchored;
        };
        let dt_s = t_s - anchor.t_s;
        if dt_s <= 0.0 {
            return UpdateOutcome::Ignored;
        }
        let period_s = std::f64::consts::TAU / self.omega_radps;
        if dt_s > self.params.max_interval_fraction * period_s {
            self.x[4] = y;
            self.anchor = Some(Anchor { t_s, gains, point });
            return UpdateOutcome::Gap;
        }

        let k = interval_gain(self.omega_radps, dt_s);
        if self.params.state_noise.is_none() {
            self.rescale(k);
        } else {
            self.k = Some(k);
        }
        let moved = match (anchor.point, point) {
            (Some(a), Some(b)) if self.params.model == MeasurementModel::Displacement => {
                Some([b[0] - a[0], b[1] - a[1]])
            }
            _ => None,
        };
        let path_m = match (moved, point) {
            (Some(_), Some(p)) => self.centre_moved(p, dt_s),
            _ => 0.0,
        };
        self.predict(dt_s, path_m);

        let tm = anchor.t_s + 0.5 * dt_s;
        let (s, co) = (self.omega_radps * tm).sin_cos();
        let r = self.params.r + extra_var.max(0.0);
        let (h, c_row) = self.measurement(&anchor.gains, s, co, k, moved);
        let pct = self.p * c_row;
        let innovation_var = (c_row.transpose() * pct)[(0, 0)] + r;
        if !(innovation_var.is_finite() && innovation_var > 0.0) {
            return self.fail();
        }
        let gain = pct / innovation_var;
        self.x += gain * (y - h);
        // Joseph form keeps P symmetric positive semi-definite despite rounding.
        let i_lc = Mat5::identity() - gain * c_row.transpose();
        self.p = i_lc * self.p * i_lc.transpose() + gain * gain.transpose() * r;

        // Carry X5 forward from f(t1) to f(t2) with the posterior, and the covariance with it.
        let (h_post, c_post) = self.measurement(&anchor.gains, s, co, k, moved);
        let mut g = Mat5::identity();
        g.set_row(4, &c_post.transpose());
        self.x[4] = h_post;
        self.p = g * self.p * g.transpose();
        self.p = 0.5 * (self.p + self.p.transpose());

        self.anchor = Some(Anchor { t_s, gains, point });
        // Only `q_grad_ref` reads the peak.
        if self.params.state_noise.is_some_and(|sn| sn.q_grad_ref > 0.0) {
            let bound = self.x[0].hypot(self.x[1]) - 2.0 * (self.p[(0, 0)] + self.p[(1, 1)]).max(0.0).sqrt();
            if bound > 0.0 && bound.is_finite() {
                self.peak_g2 = self.peak_g2.max(bound * bound);
            }
        }
        if !self.healthy() {
            return self.fail();
        }
        UpdateOutcome::Updated
    }

    /// Moves the dither centre towards `p` over `dt_s` and returns how far it went.
    fn centre_moved(&mut self, p: [f64; 2], dt_s: f64) -> f64 {
        let Some(c) = &mut self.centre else {
            self.centre = Some(p);
            return 0.0;
        };
        let period_s = std::f64::consts::TAU / self.omega_radps;
        let w = 1.0 - (-dt_s / period_s).exp();
        let d = [w * (p[0] - c[0]), w * (p[1] - c[1])];
        c[0] += d[0];
        c[1] += d[1];
        d[0].hypot(d[1])
    }

    fn fail(&mut self) -> UpdateOutcome {
        self.reset();
        self.resets = self.resets.saturating_add(1);
        UpdateOutcome::Reset
    }

    fn healthy(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
            && self.p.iter().all(|v| v.is_finite())
            && (0..5).all(|i| self.p[(i, i)] <= self.params.p_max)
    }

    /// Keeps `X1..X4` scaled as `K/2` times the gradient (and its rate) when the interval,
    /// and so K, changes.
    fn rescale(&mut self, k_new: f64) {
        if let Some(k_old) = self.k
            && k_old != k_new
            && k_old != 0.0
        {
            let r = k_new / k_old;
            let s = Mat5::from_diagonal(&Vec5::new(r, r, r, r, 1.0));
            self.x = s * self.x;
            self.p = s * self.p * s;
        }
        self.k = Some(k_new);
    }

    /// Constant-velocity model: `X1' = X3`, `X2' = X4`; N Euler sub-steps of the covariance.
    /// `dt_s > 0` (the caller ignores non-positive intervals).
    /// `path_m` is how far the sensor point moved over the interval (state-unit noise only).
    fn predict(&mut self, dt_s: f64, path_m: f64) {
        let n = self.params.n_substeps.max(1);
        let h = dt_s / f64::from(n);
        let q = self.params.q;
        let q_diag = self.params.state_noise.map_or([q; 5], |sn| {
            // The per-metre part as a rate over this interval.
            let scale = if sn.q_grad_ref > 0.0 {
                let g2 = self.x[0] * self.x[0] + self.x[1] * self.x[1] + self.p[(0, 0)] + self.p[(1, 1)];
                let k = FULL_NOISE_BOUND_RATIO;
                (g2.max(k * k * self.peak_g2) / (sn.q_grad_ref * sn.q_grad_ref)).min(1.0)
            } else {
                1.0
            };
            let q_grad = sn.q_grad_per_s + sn.q_grad_per_m * scale * path_m / dt_s;
            [q_grad, q_grad, sn.q_rate_per_s, sn.q_rate_per_s, sn.q_f_per_s]
        });
        // A is zero but for A[0][2] = A[1][3] = 1, so A P only copies rows 2, 3 of P into rows
        // 0, 1 and P A^T columns 2, 3 into columns 0, 1; spelled out, a sub-step is 25 adds.
        for _ in 0..n {
            self.x[0] += h * self.x[2];
            self.x[1] += h * self.x[3];
            let p = self.p;
            for j in 0..5 {
                self.p[(0, j)] += h * p[(2, j)];
                self.p[(1, j)] += h * p[(3, j)];
            }
            for i in 0..5 {
                self.p[(i, 0)] += h * p[(i, 2)];
                self.p[(i, 1)] += h * p[(i, 3)];
                self.p[(i, i)] += h * q_diag[i];
            }
        }
        if let Some(sn) = self.params.state_noise {
            // Never less known than the prior: standing still (no displacement, nothing
            // observed of the gradient) would otherwise grow P without bound until the
            // divergence guard resets the filter.
            let p0 = [sn.p0_grad, sn.p0_grad, sn.p0_rate, sn.p0_rate];
            for (i, &cap) in p0.iter().enumerate() {
                let v = self.p[(i, i)];
                if v > cap {
                    let f = (cap / v).sqrt();
                    for j in 0..5 {
                        self.p[(i, j)] *= f;
                        self.p[(j, i)] *= f;
                    }
                }
            }
        }
    }

    /// `h(X)` and its Jacobian (a column) for the interval whose midpoint dither is `(s, co)`,
    /// whose `K` is `k` and over which the sensor point moved `moved` (when measured).
    fn measurement(&self, g: &DitherGains, s: f64, co: f64, k: f64, moved: Option<[f64; 2]>) -> (f64, Vec5) {
        let x = &self.x;
        let gradient_units = self.params.state_noise.is_some();
        if moved.is_some() || (gradient_units && self.params.model != MeasurementModel::SeedLiteral) {
            // The displacement: measured, or the dither's commanded one (the consistent model).
            let d = moved.unwrap_or([k * (g.c_fx * s + g.a_x * co), k * (g.a_y * s - g.c_fy * co)]);
            let (d1, d2) = if gradient_units { (d[0], d[1]) } else { (2.0 * d[0] / k, 2.0 * d[1] / k) };
            return (x[4] + d1 * x[0] + d2 * x[1], Vec5::new(d1, d2, 0.0, 0.0, 1.0));
        }
        match self.params.model {
            MeasurementModel::Consistent | MeasurementModel::Displacement => {
                let d1 = 2.0 * (g.c_fx * s + g.a_x * co);
                let d2 = 2.0 * (g.a_y * s - g.c_fy * co);
                (x[4] + d1 * x[0] + d2 * x[1], Vec5::new(d1, d2, 0.0, 0.0, 1.0))
            }
            MeasurementModel::SeedLiteral => {
                let c = self.c;
                let h = x[4] + 2.0 * c * x[0] * x[4] * co + 2.0 * g.a_y * x[0] * s + 2.0 * g.a_x * x[1] * co
                    - 2.0 * c * x[1] * x[4] * s;
                let jac = Vec5::new(
                    2.0 * c * x[4] * co + 2.0 * g.a_y * s,
                    2.0 * g.a_x * co - 2.0 * c * x[4] * s,
                    0.0,
                    0.0,
                    1.0 + 2.0 * c * x[0] * co - 2.0 * c * x[1] * s,
                );
                (h, jac)
            }
        }
    }
}

/// `P0`: the seed's `p0 I`, or per state in the state's units.
fn initial_covariance(params: &GekfParams) -> Mat5 {
    match params.state_noise {
        None => Mat5::identity() * params.p0,
        Some(StateNoise { p0_grad, p0_rate, p0_f, .. }) => {
            Mat5::from_diagonal(&Vec5::new(p0_grad, p0_grad, p0_rate, p0_rate, p0_f))
        }
    }
}

fn gains_finite(g: &DitherGains) -> bool {
    g.c_fx.is_finite() && g.c_fy.is_finite() && g.a_x.is_finite() && g.a_y.is_finite()
}
