//! The still finish's evidence (docs/derivation.md section 7, "The still finish"): whether the
//! sensor point has stayed put. Once near the lamp, the approach moves the point along the
//! estimate at a speed proportional to it, and the dither circles its centre, so the point's
//! net displacement over a window is the approach's gradient averaged over the window: a
//! point that stays within a small disc for seconds is where that average vanishes. Many
//! seconds of samples back it, where the estimate of one instant, with the dither died out,
//! cannot tell the last centimetres under a noisy sensor.

use crate::params::HomingParams;

/// The sensor point's recent path in blocks of `stall_hold_s`: the mean point of the block
/// in progress and of the last whole one. The dither circles the centre, so a block's mean is
/// the centre; two blocks whose means lie within `stall_radius_m` say the centre has stopped
/// moving, i.e. the approach's gradient averaged over the blocks is near zero.
#[derive(Debug, Clone, Copy, Default)]
pub struct Stall {
    /// When the block in progress began, its sum and count.
    block_start_s: Option<f64>,
    sum: [f64; 2],
    n: u32,
    /// The mean point of the last whole block.
    prev_mean: Option<[f64; 2]>,
    /// The last two whole blocks' means lay within the radius.
    still: bool,
}

impl Stall {
    /// One sensor point (the odometry's) at `t_s`.
    pub fn update(&mut self, p: &HomingParams, t_s: f64, point: [f64; 2]) {
        if !(point[0].is_finite() && point[1].is_finite() && t_s.is_finite()) {
            self.reset();
            return;
        }
        let start = *self.block_start_s.get_or_insert(t_s);
        self.sum[0] += point[0];
        self.sum[1] += point[1];
        self.n = self.n.saturating_add(1);
        if t_s - start < p.stall_hold_s {
            return;
        }
        let n = f64::from(self.n);
        let mean = [self.sum[0] / n, self.sum[1] / n];
        self.still = self.prev_mean.is_some_and(|m| (mean[0] - m[0]).hypot(mean[1] - m[1]) <= p.stall_radius_m);
        self.prev_mean = Some(mean);
        (self.block_start_s, self.sum, self.n) = (None, [0.0; 2], 0);
    }

    /// The last two whole blocks' mean points lay within `stall_radius_m` of each other.
    pub fn is_still(&self) -> bool {
        self.still
    }

    /// Forgets the path (not near, a reset, a resume).
    pub fn reset(&mut self) {
        *self = Stall::default();
    }
}
