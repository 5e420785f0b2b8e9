//! The fleet stage (docs/derivation.md section 8): what the tick does with the other robots'
//! reports ([`Neighbour`], from the fleet link). Two rules, each off when no neighbour is
//! known, so a robot alone runs exactly the single-robot tick:
//!
//! - **fusion** ([`Fleet::assist`], before the controller steps): the approach steers by the
//!   information-weighted fusion of the own gradient estimate and each fresh neighbour's,
//!   carried to this robot's sensor point with a transport variance that grows with the
//!   distance; the filter, the dither and the finish keep the own estimate;
//! - **separation** ([`Fleet::separate`], after it): no demand closes on a neighbour inside its
//!   keep-out distance (`0.30 m + pos_bound_m + margin`, plus a buffer when the neighbour has
//!   priority and moves: it reads brighter), and a robot inside it is pushed out; a robot that
//!   reports found stays still and has priority.
//!
//! Neighbours are remembered in a fixed table: a report older than [`FRESH_NS`] no longer
//! informs the estimate, one older than [`LINK_LOST_NS`] is lost and stays an obstacle: where
//! it was last seen if it stood still (found, or parked), else extrapolated along its last
//! velocity for [`LOST_MOVING_NS`] with its disc growing at the drive's top speed, then held
//! there. It is forgotten only when a newer report replaces it (or the table is full).

use lightseek_core::Assist;

use crate::reading::Neighbour;

/// Most neighbours the tick remembers (a fixed table: no allocation).
pub const MAX_NEIGHBOURS: usize = 8;
/// A report at most this old informs the gradient fusion.
pub const FRESH_NS: u64 = 500_000_000;
/// A report older than this is from a lost link.
pub const LINK_LOST_NS: u64 = 1_000_000_000;
/// A lost neighbour that was moving is extrapolated this long, then held where that put it.
pub const LOST_MOVING_NS: u64 = 2_000_000_000;
/// The separation between sensor points the fleet keeps, before the drift bounds.
pub const SEPARATION_M: f64 = 0.30;
/// Kept on top of the separation and the bounds (the odometry runs up to two ticks behind,
/// the link 100-200 ms).
pub const MARGIN_M: f64 = 0.05;
/// How much further a robot keeps from a neighbour that has priority.
pub const BUFFER_M: f64 = 0.15;
/// The largest velocity a push out of a keep-out disc adds.
pub const PUSH_MPS: f64 = 0.10;
/// A neighbour's disc grows this fast while it is lost and was moving (the Burger's top speed).
pub const LOST_SPEED_MPS: f64 = 0.22;
/// Slower than this (its reports' velocity averaged over [`VELOCITY_TAU_S`]), a neighbour
/// stands still.
pub const STILL_MPS: f64 = 0.04;
/// The time constant of a neighbour's averaged velocity.
pub const VELOCITY_TAU_S: f64 = 2.0;
/// A robot lost with a brighter moving neighbour stops closing in once its gradient has fallen
/// below this fraction of the approach's reference: past the gradient's peak, about the lamp's
/// height from it (`|grad ln I|` of a lamp at height `h` peaks at `r = h`).
pub const YIELD_PEAK_FRACTION: f64 = 0.9;
/// Two gradient rays that cross at less than this angle do not place the source.
pub const MIN_CROSSING_RAD: f64 = 0.35;
/// Added to a disc placed where two gradient rays cross.
pub const TRIANGULATION_MARGIN_M: f64 = 0.15;
/// The transport variance's factor: a gradient carried `s` metres may be off by
/// `TRANSPORT_PER_M * s * max(|g_own|, |g_neighbour|)`.
pub const TRANSPORT_PER_M: f64 = 2.0;

/// One remembered neighbour.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Known {
    last: Neighbour,
    /// This robot's newest raw reading when `last` arrived: whether the neighbour read
    /// brighter is judged against it, so a lost neighbour keeps the priority it had.
    mine_then: f64,
    /// Its velocity between its last two reports.
    velocity: [f64; 2],
}

/// This robot as the separation sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Me {
    /// Its sensor point, controller frame.
    pub(crate) point: [f64; 2],
    /// Its newest raw reading.
    pub(crate) value_raw: f64,
    /// It reports found.
    pub(crate) found: bool,
    /// Its own gradient estimate, and the approach's reference and near latch (section 7).
    pub(crate) grad: [f64; 2],
    pub(crate) reference_grad: f64,
    pub(crate) near: bool,
}

/// The table of neighbours.
#[derive(Debug, Clone, Default)]
pub(crate) struct Fleet {
    known: [Option<Known>; MAX_NEIGHBOURS],
}

fn finite(n: &Neighbour) -> bool {
    let c = &n.cov;
    [n.point[0], n.point[1], n.heading_rad, n.pos_bound_m, n.value_raw, n.grad[0], n.grad[1]]
        .iter()
        .chain([c[0][0], c[0][1], c[1][0], c[1][1]].iter())
        .all(|v| v.is_finite())
        && n.pos_bound_m >= 0.0
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// The inverse of a symmetric 2x2 matrix, `None` when it is not positive definite.
fn inverse(m: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    (m[0][0] > 0.0 && det > 0.0 && det.is_finite()).then(|| {
        let k = 1.0 / det;
        [[k * m[1][1], -k * m[0][1]], [-k * m[1][0], k * m[0][0]]]
    })
}

impl Fleet {
    /// True when no neighbour is remembered: the tick is the single robot's.
    pub(crate) fn is_empty(&self) -> bool {
        self.known.iter().all(Option::is_none)
    }

    /// Takes the tick's reports at `now_ns`: each finite one replaces an older one of the same
    /// robot (its velocity from the two); a full table drops its oldest.
    pub(crate) fn take(&mut self, reports: &[Neighbour], mine: f64) {
        for n in reports.iter().filter(|n| finite(n)) {
            match self.known.iter_mut().flatten().find(|k| k.last.id == n.id) {
                Some(k) if n.t_sample_ns > k.last.t_sample_ns => {
                    let dt_s = (n.t_sample_ns - k.last.t_sample_ns) as f64 * 1e-9;
                    let v = [(n.point[0] - k.last.point[0]) / dt_s, (n.point[1] - k.last.point[1]) / dt_s];
                    // Averaged over VELOCITY_TAU_S: the dither's back and forth (a period of
                    // 2 s in tb3) is not where the robot goes.
                    let w = (dt_s / VELOCITY_TAU_S).min(1.0);
                    if v[0].is_finite() && v[1].is_finite() {
                        k.velocity =
                            [k.velocity[0] + w * (v[0] - k.velocity[0]), k.velocity[1] + w * (v[1] - k.velocity[1])];
                    }
                    k.last = *n;
                    k.mine_then = mine;
                }
                Some(_) => {}
                None => {
                    let slot = match self.known.iter().position(Option::is_none) {
                        Some(i) => i,
                        None => (0..MAX_NEIGHBOURS)
                            .min_by_key(|&i| self.known[i].map_or(0, |k| k.last.t_sample_ns))
                            .unwrap_or(0),
                    };
                    self.known[slot] = Some(Known { last: *n, mine_then: mine, velocity: [0.0; 2] });
                }
            }
        }
    }

    fn stood_still(k: &Known) -> bool {
        k.last.found || norm(k.velocity) < STILL_MPS
    }

    /// The fused gradient for the approach at `point` from the own `grad` and `cov`, or `None`
    /// when no fresh neighbour contributes (or the fusion is not finite).
    pub(crate) fn assist(
        &self,
        now_ns: u64,
        point: Option<[f64; 2]>,
        grad: [f64; 2],
        cov: [[f64; 2]; 2],
    ) -> Option<Assist> {
        let p = point?;
        // Information form: A = sum of inverse covariances, b = sum of A_k g_k.
        let own = inverse(cov).unwrap_or([[0.0; 2]; 2]);
        let mut a = own;
        let mut b = [own[0][0] * grad[0] + own[0][1] * grad[1], own[1][0] * grad[0] + own[1][1] * grad[1]];
        let mut used = 0;
        for k in self.known.iter().flatten() {
            let n = &k.last;
            let fresh = now_ns.saturating_sub(n.t_sample_ns) <= FRESH_NS;
            if !(fresh && n.estimate_valid && n.position_valid && !n.stale_input && !n.found) {
                continue;
            }
            let s = norm([n.point[0] - p[0], n.point[1] - p[1]]) + n.pos_bound_m;
            let t = (TRANSPORT_PER_M * s * norm(grad).max(norm(n.grad))).powi(2);
            let Some(w) = inverse([[n.cov[0][0] + t, n.cov[0][1]], [n.cov[1][0], n.cov[1][1] + t]]) else {
                continue;
            };
            for i in 0..2 {
                for j in 0..2 {
                    a[i][j] += w[i][j];
                }
                b[i] += w[i][0] * n.grad[0] + w[i][1] * n.grad[1];
            }
            used += 1;
        }
        if used == 0 {
            return None;
        }
        let cov = inverse(a)?;
        let grad = [cov[0][0] * b[0] + cov[0][1] * b[1], cov[1][0] * b[0] + cov[1][1] * b[1]];
        let ok = grad.iter().chain(cov.iter().flatten()).all(|v| v.is_finite());
        ok.then_some(Assist { grad, cov })
    }

    /// The demand `u` (the sensor point's velocity) after the separation rules at `now_ns`.
    /// Finite in, finite out; a found robot's demand is left as it is (zero).
    pub(crate) fn separate(&self, now_ns: u64, me: Me, u: [f64; 2]) -> [f64; 2] {
        if me.found || !(u[0].is_finite() && u[1].is_finite()) {
            return u;
        }
        let mut out = u;
        // No closing on any disc (twice: removing one closing component can make another),
        // then the pushes out.
        // Each disc once per tick (a fixed table: no allocation), then read three times.
        let occupied = self.known.iter().flatten().any(|o| o.last.found);
        let mut table = [None; MAX_NEIGHBOURS];
        for (slot, k) in table.iter_mut().zip(self.known.iter().flatten()) {
            *slot = Self::disc(k, now_ns, me, occupied);
        }
        let discs = table.iter().flatten();
        for _ in 0..2 {
            for d in discs.clone() {
                let closing = out[0] * d.n[0] + out[1] * d.n[1];
                if d.r < d.zone && closing < 0.0 {
                    out[0] -= closing * d.n[0];
                    out[1] -= closing * d.n[1];
                }
            }
        }
        for d in discs {
            if d.r < d.zone {
                let depth = if d.priority { d.zone - d.r } else { d.keep - d.r };
                let push = PUSH_MPS * (depth / BUFFER_M).min(1.0);
                out[0] += push * d.n[0];
                out[1] += push * d.n[1];
            }
        }
        // Lost with a brighter neighbour on its way to the source: that neighbour will
        // occupy it, so this robot does not close in past the gradient's peak (|g| below
        // YIELD_PEAK_FRACTION of the approach's reference, near latched): no demand along its
        // own gradient there.
        let g = norm(me.grad);
        let yielding = self.known.iter().flatten().any(|k| {
            now_ns.saturating_sub(k.last.t_sample_ns) > LINK_LOST_NS
                && !Self::stood_still(k)
                && k.last.value_raw > k.mine_then
        });
        if yielding && me.near && g > 0.0 && g < YIELD_PEAK_FRACTION * me.reference_grad {
            let n = [me.grad[0] / g, me.grad[1] / g];
            let along = out[0] * n[0] + out[1] * n[1];
            if along > 0.0 {
                out[0] -= along * n[0];
                out[1] -= along * n[1];
            }
        }
        if out[0].is_finite() && out[1].is_finite() { out } else { [0.0; 2] }
    }

    /// Neighbour `k`'s keep-out disc as this robot sees it now, `None` if its position is not
    /// usable; `occupied`: some neighbour is known to occupy the source.
    fn disc(k: &Known, now_ns: u64, me: Me, occupied: bool) -> Option<Disc> {
        let n = &k.last;
        if !n.position_valid {
            return None;
        }
        let age_ns = now_ns.saturating_sub(n.t_sample_ns);
        let (mut q, mut bound) = (n.point, n.pos_bound_m);
        let lost_moving = age_ns > LINK_LOST_NS && !Self::stood_still(k);
        let brighter_then = !n.stale_input && n.value_raw > k.mine_then;
        // Only while nobody is known to occupy the source.
        if let Some(lamp) = (lost_moving && brighter_then && !occupied && n.estimate_valid)
            .then(|| crossing(n.point, n.grad, me.point, me.grad))
            .flatten()
        {
            // Lost on its way to the source, ahead of this robot: it will occupy the source,
            // which lies on its last gradient's ray and on this robot's own.
            q = lamp;
            bound += TRIANGULATION_MARGIN_M;
        } else if lost_moving {
            // Lost while moving: where it was heading, its disc growing at top speed, for
            // LOST_MOVING_NS; then held there.
            let lost_ns = (age_ns - LINK_LOST_NS).min(LOST_MOVING_NS);
            let a_s = (LINK_LOST_NS + lost_ns) as f64 * 1e-9;
            let v = k.velocity;
            let speed = norm(v);
            let scale = if speed > LOST_SPEED_MPS { LOST_SPEED_MPS / speed } else { 1.0 };
            q = [q[0] + scale * v[0] * a_s, q[1] + scale * v[1] * a_s];
            bound += LOST_SPEED_MPS * lost_ns as f64 * 1e-9;
        }
        let e = [me.point[0] - q[0], me.point[1] - q[1]];
        let r = norm(e);
        let n_hat = if r > 1e-9 { [e[0] / r, e[1] / r] } else { [1.0, 0.0] };
        let keep = SEPARATION_M + MARGIN_M + bound;
        let lost = age_ns > LINK_LOST_NS;
        let mine = if lost { k.mine_then } else { me.value_raw };
        let priority = n.found || (!n.stale_input && n.value_raw > mine);
        // A found neighbour does not move: no buffer beyond its disc (a robot is only kept
        // out of it); one that moves with priority gets the buffer, room to pass.
        let zone = if n.found {
            keep
        } else if priority {
            keep + BUFFER_M
        } else {
            keep
        };
        Some(Disc { n: n_hat, r, keep, zone, priority })
    }
}

/// Where the ray from `a` along `ga` crosses the ray from `b` along `gb`, both forward and at
/// least [`MIN_CROSSING_RAD`] apart; `None` otherwise.
fn crossing(a: [f64; 2], ga: [f64; 2], b: [f64; 2], gb: [f64; 2]) -> Option<[f64; 2]> {
    let (na, nb) = (norm(ga), norm(gb));
    if !(na > 0.0 && nb > 0.0) {
        return None;
    }
    let (u, v) = ([ga[0] / na, ga[1] / na], [gb[0] / nb, gb[1] / nb]);
    let cross = u[0] * v[1] - u[1] * v[0];
    if cross.abs() < MIN_CROSSING_RAD.sin() || u[0] * v[0] + u[1] * v[1] < 0.0 {
        return None;
    }
    // a + s u = b + t v.
    let d = [b[0] - a[0], b[1] - a[1]];
    let s = (d[0] * v[1] - d[1] * v[0]) / cross;
    let t = (d[0] * u[1] - d[1] * u[0]) / cross;
    let p = [a[0] + s * u[0], a[1] + s * u[1]];
    (s > 0.0 && t > 0.0 && p[0].is_finite() && p[1].is_finite()).then_some(p)
}

/// A neighbour's keep-out disc.
#[derive(Debug, Clone, Copy)]
struct Disc {
    /// From the neighbour to this robot, unit.
    n: [f64; 2],
    /// The distance between the sensor points.
    r: f64,
    /// Inside this, pushed out.
    keep: f64,
    /// Inside this, no closing (and, with priority, pushed out).
    zone: f64,
    /// The neighbour goes first.
    priority: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn neighbour(id: u32, t_ms: u64, point: [f64; 2]) -> Neighbour {
        Neighbour {
            id,
            t_sample_ns: t_ms * 1_000_000,
            point,
            value_raw: 100.0,
            grad: [1.0, 0.0],
            cov: [[0.01, 0.0], [0.0, 0.01]],
            position_valid: true,
            estimate_valid: true,
            ..Neighbour::default()
        }
    }

    const ME: Me =
        Me { point: [0.0, 0.0], value_raw: 200.0, found: false, grad: [0.0, 0.0], reference_grad: 0.0, near: false };

    #[test]
    fn with_no_neighbour_nothing_changes() {
        let f = Fleet::default();
        assert!(f.is_empty());
        assert_eq!(f.assist(0, Some([0.0; 2]), [1.0, 2.0], [[1.0, 0.0], [0.0, 1.0]]), None);
        assert_eq!(f.separate(0, ME, [0.1, 0.2]), [0.1, 0.2]);
    }

    #[test]
    fn a_fresh_neighbour_sharpens_the_gradient_and_a_far_one_counts_less() {
        let mut f = Fleet::default();
        f.take(&[neighbour(2, 1000, [0.5, 0.0])], 200.0);
        let own = [[0.04, 0.0], [0.0, 0.04]];
        let a = f.assist(1_000_000_000, Some([0.0; 2]), [0.8, 0.0], own).unwrap();
        assert!(a.cov[0][0] < 0.04 && a.cov[1][1] < 0.04, "{a:?}");
        assert!(a.grad[0] > 0.8 && a.grad[0] < 1.0, "{a:?}");
        // The transport variance at 0.5 m: (2 x 0.5 x 1)^2 = 1 on top of 0.01.
        let t = (2.0_f64 * 0.5 * 1.0).powi(2) + 0.01;
        let expect = 1.0 / (1.0 / 0.04 + 1.0 / t);
        assert!((a.cov[0][0] - expect).abs() < 1e-12, "{a:?}");
        // Stale: no longer fused.
        assert_eq!(f.assist(1_600_000_000, Some([0.0; 2]), [0.8, 0.0], own), None);
    }

    #[test]
    fn a_demand_never_closes_on_a_neighbour_inside_its_disc_and_is_pushed_out() {
        let mut f = Fleet::default();
        f.take(&[neighbour(2, 1000, [0.3, 0.0])], 200.0);
        // Straight at it: the closing part goes, and the push points away.
        let u = f.separate(1_000_000_000, ME, [0.2, 0.05]);
        assert!(u[0] < 0.0 && (u[1] - 0.05).abs() < 1e-12, "{u:?}");
        // Away from it: kept, plus the push.
        let u = f.separate(1_000_000_000, ME, [-0.1, 0.0]);
        assert!(u[0] < -0.1, "{u:?}");
        // Outside the disc (a dim neighbour, no buffer): untouched.
        let far = Me { point: [-0.2, 0.0], ..ME };
        assert_eq!(f.separate(1_000_000_000, far, [0.2, 0.0]), [0.2, 0.0]);
        // A found robot stays still.
        assert_eq!(f.separate(1_000_000_000, Me { found: true, ..ME }, [0.0, 0.0]), [0.0, 0.0]);
    }

    #[test]
    fn a_lost_neighbour_stays_an_obstacle_where_it_stood_or_was_heading() {
        let mut f = Fleet::default();
        let mut still = neighbour(2, 1000, [0.3, 0.0]);
        still.found = true;
        f.take(&[still], 200.0);
        // 0.5 m/s north for 3 s, reported at 10 Hz.
        for k in 0..30 {
            f.take(&[neighbour(3, 1000 + 100 * k, [-0.3, 0.05 * k as f64])], 200.0);
        }
        let ids: Vec<u32> = f.known.iter().flatten().map(|k| k.last.id).collect();
        assert_eq!(ids, [2, 3]);
        // 100 s later: the found one still blocks the way to it.
        assert!(f.separate(100_000_000_000, ME, [0.2, 0.0])[0] < 0.0);
        // The moving one (its averaged velocity 0.5 (1 - e^-1.45) m/s north, capped at
        // 0.22 m/s) is held 3 s x 0.22 m/s north of where it was, its disc 0.35 + 0.44 m: a
        // robot 0.2 m north of there is pushed out.
        let there = Me { point: [-0.3, 1.45 + 0.66 + 0.2], ..ME };
        let u = f.separate(100_000_000_000, there, [0.0, -0.2]);
        assert!(u[1] > 0.0, "{u:?}");
    }

    #[test]
    fn lost_with_a_brighter_moving_neighbour_a_robot_stops_closing_in_past_the_gradients_peak() {
        let mut f = Fleet::default();
        // Robot 2, far away (no disc here), brighter than this robot was when it reported,
        // moving north.
        let mut n = neighbour(2, 1000, [5.0, 5.0]);
        n.value_raw = 300.0;
        for k in 0..60 {
            (n.t_sample_ns, n.point) = ((1000 + 100 * k) * 1_000_000, [5.0, 5.0 + 0.02 * k as f64]);
            f.take(&[n], 200.0);
        }
        let past_peak = Me { grad: [0.5, 0.0], reference_grad: 1.0, near: true, value_raw: 400.0, ..ME };
        // Fresh: nothing changes.
        assert_eq!(f.separate(7_000_000_000, past_peak, [0.2, 0.1]), [0.2, 0.1]);
        // Lost: no demand along the gradient, the rest kept; one away from it is kept.
        assert_eq!(f.separate(10_000_000_000, past_peak, [0.2, 0.1]), [0.0, 0.1]);
        assert_eq!(f.separate(10_000_000_000, past_peak, [-0.2, 0.1]), [-0.2, 0.1]);
        // Before the peak (|g| at 0.95 of the reference), or not near: it goes on.
        let before = Me { grad: [0.95, 0.0], ..past_peak };
        assert_eq!(f.separate(10_000_000_000, before, [0.2, 0.1]), [0.2, 0.1]);
        assert_eq!(f.separate(10_000_000_000, Me { near: false, ..past_peak }, [0.2, 0.1]), [0.2, 0.1]);
        // A dimmer lost neighbour does not make it yield.
        let mut g = Fleet::default();
        n.value_raw = 100.0;
        for k in 0..60 {
            (n.t_sample_ns, n.point) = ((1000 + 100 * k) * 1_000_000, [5.0, 5.0 + 0.02 * k as f64]);
            g.take(&[n], 200.0);
        }
        assert_eq!(g.separate(10_000_000_000, past_peak, [0.2, 0.1]), [0.2, 0.1]);
    }

    #[test]
    fn two_gradient_rays_place_the_source_where_they_cross() {
        // From (2, -1) and (2, 1), both pointing at the origin.
        let p = crossing([2.0, -1.0], [-2.0, 1.0], [2.0, 1.0], [-2.0, -1.0]).unwrap();
        assert!(p[0].abs() < 1e-12 && p[1].abs() < 1e-12, "{p:?}");
        // Nearly parallel (10 degrees), diverging, or behind: nothing.
        let a = 10f64.to_radians();
        assert_eq!(crossing([0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [a.cos(), -a.sin()]), None);
        assert_eq!(crossing([2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [2.0, 1.0]), None);
        assert_eq!(crossing([2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, -1.0]), None);
        assert_eq!(crossing([2.0, -1.0], [0.0, 0.0], [2.0, 1.0], [-2.0, -1.0]), None);
    }

    #[test]
    fn non_finite_reports_are_never_taken() {
        let mut f = Fleet::default();
        let mut bad = neighbour(2, 1000, [f64::NAN, 0.0]);
        f.take(&[bad], 200.0);
        bad.point = [0.0, 0.0];
        bad.cov[0][1] = f64::INFINITY;
        f.take(&[bad], 200.0);
        bad.cov[0][1] = 0.0;
        bad.pos_bound_m = -1.0;
        f.take(&[bad], 200.0);
        assert!(f.is_empty());
    }
}
