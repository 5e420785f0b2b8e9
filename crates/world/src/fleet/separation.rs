//! How close the robots came: the minimum distance between sensor points (the quantity the
//! fleet's separation target is written in) and between bodies, and the contacts, judged
//! from the worlds' truth at common instants. The simulated robots do not push each other:
//! a contact is recorded, not resolved, so a run with one is physically invalid from then on.

use lightseek_tb3::Pose;
use nalgebra::Vector2;

/// The Burger's body as a circle: the navigation radius ROBOTIS publishes for it, which
/// covers its 0.14 m square chassis and the 0.178 m wheel track.
pub const BODY_RADIUS_M: f64 = 0.105;

/// The chassis centre sits this far behind the wheel axle (base_footprint) on the robot's x
/// axis (ROBOTIS's model places the chassis's collision box there).
pub const BODY_BEHIND_AXLE_M: f64 = 0.032;

/// The centre of the body circle of a robot whose axle midpoint is at `axle`.
pub fn body_centre(axle: &Pose) -> Vector2<f64> {
    let (s, c) = axle.theta_rad.sin_cos();
    Vector2::new(axle.x_m - BODY_BEHIND_AXLE_M * c, axle.y_m - BODY_BEHIND_AXLE_M * s)
}

/// `Some((centre distance, two radii))` when the bodies of robots with axles at `a` and `b`
/// overlap.
pub fn bodies_overlap(a: &Pose, b: &Pose) -> Option<(f64, f64)> {
    let distance_m = (body_centre(a) - body_centre(b)).norm();
    let min_m = 2.0 * BODY_RADIUS_M;
    (distance_m < min_m).then_some((distance_m, min_m))
}

/// A distance between two robots (indices into the slice [`Separation::record`] was given)
/// at an instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationPair {
    /// World time.
    pub t_s: f64,
    /// The first robot's index.
    pub a: usize,
    /// The second robot's index (> `a`).
    pub b: usize,
    /// The distance (between sensor points, or body clearance: centre distance minus two
    /// radii, negative when the bodies overlap).
    pub distance_m: f64,
}

/// Minimum separation and contacts over a run.
#[derive(Debug, Clone, Default)]
pub struct Separation {
    min_sensor: Option<SeparationPair>,
    min_clearance: Option<SeparationPair>,
    first_contact: Option<SeparationPair>,
    contacts: u64,
    /// Per pair (a, b), in order: overlapping at the last instant.
    in_contact: Vec<bool>,
    instants: u64,
}

impl Separation {
    /// Nothing recorded yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// One instant: every robot's axle pose and sensor point (x, y), in one frame and at one
    /// time. Non-finite positions are skipped (they cannot be judged).
    pub fn record(&mut self, t_s: f64, robots: &[(Pose, [f64; 2])]) {
        let pairs = robots.len() * robots.len().saturating_sub(1) / 2;
        if self.in_contact.len() != pairs {
            self.in_contact = vec![false; pairs];
        }
        self.instants += 1;
        let mut k = 0;
        for a in 0..robots.len() {
            for b in a + 1..robots.len() {
                let (pa, sa) = &robots[a];
                let (pb, sb) = &robots[b];
                let sensor_m = (sa[0] - sb[0]).hypot(sa[1] - sb[1]);
                let clearance_m = (body_centre(pa) - body_centre(pb)).norm() - 2.0 * BODY_RADIUS_M;
                let finite = sensor_m.is_finite() && clearance_m.is_finite();
                if finite {
                    let sensor = SeparationPair { t_s, a, b, distance_m: sensor_m };
                    let clearance = SeparationPair { t_s, a, b, distance_m: clearance_m };
                    if self.min_sensor.is_none_or(|m| sensor_m < m.distance_m) {
                        self.min_sensor = Some(sensor);
                    }
                    if self.min_clearance.is_none_or(|m| clearance_m < m.distance_m) {
                        self.min_clearance = Some(clearance);
                    }
                    let touching = clearance_m < 0.0;
                    if let Some(state) = self.in_contact.get_mut(k) {
                        if touching && !*state {
                            self.contacts += 1;
                            self.first_contact.get_or_insert(clearance);
                        }
                        *state = touching;
                    }
                }
                k += 1;
            }
        }
    }

    /// The closest two sensor points came, when and which robots.
    pub fn min_sensor(&self) -> Option<SeparationPair> {
        self.min_sensor
    }

    /// The smallest body clearance (negative: the bodies overlapped).
    pub fn min_clearance(&self) -> Option<SeparationPair> {
        self.min_clearance
    }

    /// The first time two bodies touched.
    pub fn first_contact(&self) -> Option<SeparationPair> {
        self.first_contact
    }

    /// How many times a pair of bodies started touching.
    pub fn contacts(&self) -> u64 {
        self.contacts
    }

    /// Instants recorded.
    pub fn instants(&self) -> u64 {
        self.instants
    }
}
