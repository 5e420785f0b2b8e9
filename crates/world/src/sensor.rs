//! Light sensor model: sampling rate, noise, quantisation, saturation, ambient drift and
//! delivery latency.
//!
//! The controller never sees the true field; it sees what a sensor like the BH1750 would
//! hand it, late and noisy. One reading of a true value `I` at time `t` is
//! `clamp(q * round((I + d(t) + s n) / q))` with `s = hypot(noise_rel (I + d(t)), noise_abs)`,
//! `n ~ N(0, 1)` fresh per sample, `q` the quantum and `d(t)` the slow ambient drift
//! ([`crate::drift`]); docs/tuning-tb3.md says what each preset sets. All randomness comes
//! from ChaCha8 streams seeded by the model, so a run is reproducible on every platform.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::drift::AmbientDrift;
use crate::validate::{InvalidValue, finite, non_negative, positive};

/// The BH1750's step in low-resolution mode (datasheet: 4 lx).
pub const BH1750_LOW_RES_STEP_LX: f64 = 4.0;

/// Default correlation time of the ambient drift: a minute, slow against a 120 s run's
/// approach but not constant over it.
pub const DEFAULT_DRIFT_TAU_S: f64 = 60.0;

/// Readings that can wait for delivery at once; bounds `latency_s / period_s`.
pub const PENDING_CAPACITY: usize = 64;

/// Tolerance when comparing a poll time against a sample or delivery instant, so that
/// `k * dt` accumulated in floating point still hits `n * period` on the same step.
const TIME_EPS_S: f64 = 1e-9;

/// Configuration of a light sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightSensorModel {
    /// Time between samples.
    pub period_s: f64,
    /// Time of the first sample; samples fall at `phase_s + k * period_s`.
    pub phase_s: f64,
    /// Delay from the sample instant until the reading reaches the caller.
    pub latency_s: f64,
    /// Noise standard deviation relative to the true value (0.01 = 1 %): shot noise, gain
    /// ripple, lamp flicker that scales with the light.
    pub noise_rel: f64,
    /// Noise standard deviation in value units, independent of the value (the floor:
    /// electronics, stray light). Adds to the relative part in quadrature.
    pub noise_abs: f64,
    /// Output resolution (value per count); 0 means unquantised. Applied after the noise.
    pub quantum: f64,
    /// Stationary standard deviation of the slow ambient drift, in value units; 0: none.
    pub ambient_drift: f64,
    /// Correlation time of the ambient drift.
    pub ambient_drift_tau_s: f64,
    /// Lowest value the sensor can report, if any.
    pub min_value: Option<f64>,
    /// Highest value the sensor can report (saturation), if any.
    pub max_value: Option<f64>,
    /// Seed of the noise stream.
    pub seed: u64,
    /// Seed of the ambient drift's stream; none: drawn from `seed`. The room's drift is one
    /// for every robot in it, so a fleet gives all its sensors the same drift seed and each
    /// its own noise seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drift_seed: Option<u64>,
}

impl Default for LightSensorModel {
    /// An ideal sensor at 100 Hz: no noise, latency, quantisation or limits.
    fn default() -> Self {
        LightSensorModel::ideal(0.01)
    }
}

impl LightSensorModel {
    /// Noise-free, instantaneous, unquantised sampling every `period_s`.
    pub fn ideal(period_s: f64) -> Self {
        LightSensorModel {
            period_s,
            phase_s: 0.0,
            latency_s: 0.0,
            noise_rel: 0.0,
            noise_abs: 0.0,
            quantum: 0.0,
            ambient_drift: 0.0,
            ambient_drift_tau_s: DEFAULT_DRIFT_TAU_S,
            min_value: None,
            max_value: None,
            seed: 0,
            drift_seed: None,
        }
    }

    /// A BH1750 in continuous high-resolution mode: one reading per 120 ms, count / 1.2 = lx
    /// (so the step is 1/1.2 lx), 0..65535 counts, 1 % noise. The reported value is the mean
    /// over the 120 ms integration window, so it is modelled as measured at the window's
    /// centre and delivered 60 ms later.
    pub fn bh1750_high_res(seed: u64) -> Self {
        LightSensorModel {
            period_s: 0.12,
            phase_s: 0.0,
            latency_s: 0.06,
            noise_rel: 0.01,
            noise_abs: 0.0,
            quantum: 1.0 / 1.2,
            ambient_drift: 0.0,
            ambient_drift_tau_s: DEFAULT_DRIFT_TAU_S,
            min_value: Some(0.0),
            max_value: Some(65535.0 / 1.2),
            seed,
            drift_seed: None,
        }
    }

    /// A BH1750 in continuous low-resolution mode, the fast one a seeking robot uses: a 16 ms
    /// integration read every 20 ms (50 Hz), 4 lx resolution (datasheet), 0..65535 / 1.2 lx,
    /// modelled at the window's centre and delivered 8 ms later. Noise: 1 % relative (lamp
    /// flicker and gain) plus a 1 lx floor; ambient drift 2 lx over 60 s. The 4 lx step is
    /// the coarsest part of it near a 50 lx ambient: far from the lamp the reading moves one
    /// step per several centimetres.
    pub fn bh1750_low_res(seed: u64) -> Self {
        LightSensorModel {
            period_s: 0.02,
            phase_s: 0.0,
            latency_s: 0.008,
            noise_rel: 0.01,
            noise_abs: 1.0,
            quantum: BH1750_LOW_RES_STEP_LX,
            ambient_drift: 2.0,
            ambient_drift_tau_s: DEFAULT_DRIFT_TAU_S,
            min_value: Some(0.0),
            max_value: Some(65535.0 / 1.2),
            seed,
            drift_seed: None,
        }
    }

    /// A photodiode or LDR on a `bits`-bit ADC whose full scale reads `full_scale` (value
    /// units; the divider chosen so the brightest expected light just fits): one step is
    /// `full_scale / (2^bits - 1)`, e.g. 2000 lx on the Arduino's 10 bits is 1.955 lx. 100 Hz,
    /// no latency, 0.5 % relative noise plus half a step of floor, no drift. The sketch
    /// averages several conversions per line, which a noisy input dithers below one step:
    /// this model keeps the single conversion's step, the coarser case.
    pub fn photodiode_adc(full_scale: f64, bits: u32, seed: u64) -> Self {
        let counts = (1_u64 << bits.min(32)).saturating_sub(1).max(1) as f64;
        let quantum = full_scale / counts;
        LightSensorModel {
            period_s: 0.01,
            phase_s: 0.0,
            latency_s: 0.0,
            noise_rel: 0.005,
            noise_abs: 0.5 * quantum,
            quantum,
            ambient_drift: 0.0,
            ambient_drift_tau_s: DEFAULT_DRIFT_TAU_S,
            min_value: Some(0.0),
            max_value: Some(full_scale),
            seed,
            drift_seed: None,
        }
    }

    /// Standard deviation of one reading's noise at true value `value` (before quantisation
    /// and drift): `hypot(noise_rel |value|, noise_abs)`.
    pub fn noise_std(&self, value: f64) -> f64 {
        (self.noise_rel * value.abs()).hypot(self.noise_abs)
    }

    /// The largest error one reading can have against the true value with probability about
    /// 1 - 6e-7 (a 5-sigma noise draw): 5 noise std + half a quantum + the drift's bound.
    /// What a test comparing readings with the field can allow.
    pub fn error_bound(&self, value: f64) -> f64 {
        let drift = crate::drift::BOUND_SIGMAS * self.ambient_drift;
        5.0 * self.noise_std(value + drift) + 0.5 * self.quantum + drift
    }

    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        positive("period_s", self.period_s)?;
        non_negative("phase_s", self.phase_s)?;
        non_negative("latency_s", self.latency_s)?;
        // One sample is produced per period and stays pending for `latency_s`.
        let max_latency_s = (PENDING_CAPACITY - 2) as f64 * self.period_s;
        if self.latency_s > max_latency_s {
            return Err(InvalidValue::new(
                "latency_s",
                self.latency_s,
                format!("must be at most {max_latency_s} (the pending-reading buffer holds 62 sample periods)"),
            ));
        }
        non_negative("noise_rel", self.noise_rel)?;
        non_negative("noise_abs", self.noise_abs)?;
        non_negative("quantum", self.quantum)?;
        non_negative("ambient_drift", self.ambient_drift)?;
        positive("ambient_drift_tau_s", self.ambient_drift_tau_s)?;
        if let Some(min) = self.min_value {
            finite("min_value", min)?;
        }
        if let Some(max) = self.max_value {
            finite("max_value", max)?;
            if let Some(min) = self.min_value
                && max < min
            {
                return Err(InvalidValue::new("max_value", max, format!("must be at least {min} (min_value)")));
            }
        }
        Ok(())
    }
}

/// One sensor output.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SensorReading {
    /// When the value was taken (the poll time of the sample).
    pub t_measured_s: f64,
    /// When it becomes available: `t_measured_s + latency_s`. Polling hands it out on the
    /// first poll at or after this time.
    pub t_delivered_s: f64,
    /// The measured value (noisy, quantised, clamped).
    pub value: f64,
    /// The first reading since the sensor started: a real sensor driver flags it
    /// (`FIRST_AFTER_RESET`) so the controller does not difference it against older samples.
    pub first_after_reset: bool,
}

/// A running sensor: the model plus its sample clock, noise stream and pending readings.
#[derive(Debug, Clone)]
pub struct LightSensor {
    model: LightSensorModel,
    rng: ChaCha8Rng,
    drift: AmbientDrift,
    /// Index `k` of the next sample instant `phase_s + k * period_s`.
    next_sample: u64,
    pending: [SensorReading; PENDING_CAPACITY],
    head: usize,
    len: usize,
    dropped: u64,
    /// A sample has been taken since [`LightSensor::new`].
    started: bool,
}

impl LightSensor {
    /// A sensor at its first sample instant, its noise stream seeded.
    pub fn new(model: LightSensorModel) -> Result<Self, InvalidValue> {
        model.validate()?;
        Ok(LightSensor {
            model,
            rng: ChaCha8Rng::seed_from_u64(model.seed),
            drift: AmbientDrift::new(
                model.ambient_drift,
                model.ambient_drift_tau_s,
                model.drift_seed.unwrap_or(model.seed),
            ),
            next_sample: 0,
            pending: [SensorReading::default(); PENDING_CAPACITY],
            head: 0,
            len: 0,
            dropped: 0,
            started: false,
        })
    }

    /// The model it runs.
    pub fn model(&self) -> &LightSensorModel {
        &self.model
    }

    /// Readings measured but not yet delivered.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Readings lost because the buffer was full (only if polled with time jumps backwards
    /// or far slower than delivery; zero for a validated model polled forward in time).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Time of the next sample instant.
    pub fn next_sample_s(&self) -> f64 {
        self.model.phase_s + self.next_sample as f64 * self.model.period_s
    }

    /// Advances the sensor to `t_s`: takes a sample if a sample instant has been reached
    /// (calling `true_value` only then, so an expensive field is evaluated at the sensor rate),
    /// then returns the oldest reading whose delivery time has come, if any.
    ///
    /// Poll at least once per period, in non-decreasing time: one poll takes at most one
    /// sample (missed instants are skipped) and delivers at most one reading.
    pub fn poll<F: FnOnce() -> f64>(&mut self, t_s: f64, true_value: F) -> Option<SensorReading> {
        if t_s + TIME_EPS_S >= self.next_sample_s() {
            let value = self.measure(t_s, true_value());
            let first_after_reset = !self.started;
            self.started = true;
            self.push(SensorReading {
                t_measured_s: t_s,
                t_delivered_s: t_s + self.model.latency_s,
                value,
                first_after_reset,
            });
            let elapsed_periods =
                ((t_s + TIME_EPS_S - self.model.phase_s) / self.model.period_s).floor().max(0.0) as u64;
            self.next_sample = elapsed_periods.saturating_add(1).max(self.next_sample.saturating_add(1));
        }
        self.pop_due(t_s)
    }

    /// [`poll`](Self::poll) with an already known true value.
    pub fn poll_value(&mut self, t_s: f64, true_value: f64) -> Option<SensorReading> {
        self.poll(t_s, || true_value)
    }

    /// Removes and returns the oldest reading due at `t_s` without sampling; lets a caller
    /// that polls rarely drain several due readings.
    pub fn pop_due(&mut self, t_s: f64) -> Option<SensorReading> {
        if self.len == 0 {
            return None;
        }
        let front = self.pending[self.head];
        if front.t_delivered_s > t_s + TIME_EPS_S {
            return None;
        }
        self.head = (self.head + 1) % PENDING_CAPACITY;
        self.len -= 1;
        Some(front)
    }

    /// Drift, noise, then quantisation, then the output range. NaN passes through unchanged.
    fn measure(&mut self, t_s: f64, true_value: f64) -> f64 {
        let seen = true_value + self.drift.at(t_s);
        let m = &self.model;
        let std = m.noise_std(seen);
        let mut v = seen;
        if std > 0.0 {
            let n: f64 = self.rng.sample(StandardNormal);
            v += std * n;
        }
        if m.quantum > 0.0 {
            v = (v / m.quantum).round() * m.quantum;
        }
        if let Some(min) = m.min_value
            && v < min
        {
            v = min;
        }
        if let Some(max) = m.max_value
            && v > max
        {
            v = max;
        }
        v
    }

    fn push(&mut self, reading: SensorReading) {
        if self.len == PENDING_CAPACITY {
            self.head = (self.head + 1) % PENDING_CAPACITY;
            self.len -= 1;
            self.dropped += 1;
        }
        let tail = (self.head + self.len) % PENDING_CAPACITY;
        self.pending[tail] = reading;
        self.len += 1;
    }
}
