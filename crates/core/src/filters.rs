//! First-order filters, discretised exactly for a held input.

use crate::params::HpfInit;

/// High-pass `F = f - z`, `z' = h (f - z)`.
///
/// The internal state `z` is a low-pass of the input; it starts uninitialised so the chosen
/// [`HpfInit`] can use the first measurement.
#[derive(Debug, Clone, Copy)]
pub struct HighPass {
    /// `exp(-h dt)` for the fixed step, computed once: the tick is the hot path.
    decay: f64,
    init: HpfInit,
    z: Option<f64>,
}

impl HighPass {
    /// A filter with corner `h_radps`, stepped at a fixed `dt_s`.
    pub fn new(h_radps: f64, init: HpfInit, dt_s: f64) -> Self {
        HighPass { decay: (-h_radps * dt_s).exp(), init, z: None }
    }

    /// Advances the filter by one step with the input `f` held over it and returns the
    /// output at the end of the step.
    pub fn step(&mut self, f: f64) -> f64 {
        let z = *self.z.get_or_insert(match self.init {
            HpfInit::Zero => 0.0,
            HpfInit::SteadyState => f,
        });
        let z = f + (z - f) * self.decay;
        self.z = Some(z);
        f - z
    }

    /// The current output for input `f` without advancing time.
    pub fn output(&self, f: f64) -> f64 {
        match (self.z, self.init) {
            (Some(z), _) => f - z,
            (None, HpfInit::Zero) => f,
            (None, HpfInit::SteadyState) => 0.0,
        }
    }

    /// Forgets the state; the next step re-initialises it.
    pub fn reset(&mut self) {
        self.z = None;
    }
}

/// First-order low-pass `y' = (u - y) / tau`; `tau = 0` passes the input through.
#[derive(Debug, Clone, Copy)]
pub struct LowPass {
    tau_s: f64,
    y: Option<f64>,
}

impl LowPass {
    /// A filter with time constant `tau_s` (0 = pass-through), uninitialised.
    pub fn new(tau_s: f64) -> Self {
        LowPass { tau_s, y: None }
    }

    /// Advances by `dt_s` with input `u`; the first call initialises to `u`.
    pub fn step(&mut self, u: f64, dt_s: f64) -> f64 {
        if self.tau_s <= 0.0 {
            return u;
        }
        let y = match self.y {
            None => u,
            Some(y) => u + (y - u) * (-dt_s / self.tau_s).exp(),
        };
        self.y = Some(y);
        y
    }

    /// Forgets the state: the next input initialises it again.
    pub fn reset(&mut self) {
        self.y = None;
    }
}
