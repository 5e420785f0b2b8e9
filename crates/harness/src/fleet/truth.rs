//! The fleet judged from its worlds' truth. Separation at common instants: each robot's
//! world steps on its own clock, so its poses are kept by physics step and the separation is
//! recorded at a step once every robot has reached it (a robot whose world caught up several
//! steps in one poll has only its last one; such a step is skipped). Arrival per robot, at
//! its own steps: when its sensor first came within [`ARRIVAL_RADIUS_M`] of the lamp, and
//! how far it is now.

use std::collections::VecDeque;

use lightseek_world::fleet::Separation;
use lightseek_world::{Pose, World};

/// Issue 26's "within 0.10 m" of the lamp.
pub const ARRIVAL_RADIUS_M: f64 = 0.10;

/// One robot's poses not yet judged: (physics step, axle pose, sensor point).
type Pending = VecDeque<(u64, Pose, [f64; 2])>;

/// Step-aligned truth of every robot and the separation over the run.
#[derive(Debug, Clone)]
pub struct FleetTruth {
    pending: Vec<Pending>,
    next_step: u64,
    dt_s: f64,
    scratch: Vec<(Pose, [f64; 2])>,
    separation: Separation,
    /// Per robot: world time its sensor first came within [`ARRIVAL_RADIUS_M`] of the lamp.
    arrived_s: Vec<Option<f64>>,
    /// Per robot: its sensor's distance to the lamp at its newest step.
    distance_m: Vec<f64>,
}

impl FleetTruth {
    /// For `robots` robots whose worlds step every `dt_s`.
    pub fn new(robots: usize, dt_s: f64) -> Self {
        FleetTruth {
            pending: vec![Pending::new(); robots],
            next_step: 0,
            dt_s,
            scratch: Vec::with_capacity(robots),
            separation: Separation::new(),
            arrived_s: vec![None; robots],
            distance_m: vec![f64::NAN; robots],
        }
    }

    /// Robot `i`'s world as it is now; then every step all robots have reached is judged.
    pub fn observe(&mut self, i: usize, world: &World) {
        let Some(q) = self.pending.get_mut(i) else { return };
        let step = world.steps();
        if q.back().is_none_or(|(s, ..)| *s < step) {
            let plant = world.plant();
            let sensor = plant.sensor_point();
            q.push_back((step, plant.pose(), [sensor.x, sensor.y]));
            let distance_m = (sensor - world.field().source(world.time_s())).norm();
            if let (Some(d), Some(arrived)) = (self.distance_m.get_mut(i), self.arrived_s.get_mut(i)) {
                *d = distance_m;
                if distance_m <= ARRIVAL_RADIUS_M && arrived.is_none() {
                    *arrived = Some(world.time_s());
                }
            }
        }
        self.judge();
    }

    fn judge(&mut self) {
        // No robot: no instant to judge (and `all` of none would be true forever).
        while !self.pending.is_empty()
            && self.pending.iter().all(|q| q.back().is_some_and(|(s, ..)| *s >= self.next_step))
        {
            let target = self.next_step;
            for q in &mut self.pending {
                while q.front().is_some_and(|(s, ..)| *s < target) {
                    q.pop_front();
                }
            }
            let fronts = self.pending.iter().filter_map(|q| q.front().map(|(s, ..)| *s));
            let latest = fronts.clone().max().unwrap_or(target);
            if fronts.clone().all(|s| s == target) {
                self.scratch.clear();
                self.scratch.extend(self.pending.iter().filter_map(|q| q.front().map(|(_, p, s)| (*p, *s))));
                self.separation.record(target as f64 * self.dt_s, &self.scratch);
                self.next_step = target + 1;
            } else {
                self.next_step = latest;
            }
        }
    }

    /// Minimum distances and contacts so far.
    pub fn separation(&self) -> &Separation {
        &self.separation
    }

    /// Per robot: when its sensor first came within [`ARRIVAL_RADIUS_M`] of the lamp.
    pub fn arrived_s(&self) -> &[Option<f64>] {
        &self.arrived_s
    }

    /// Per robot: its sensor's distance to the lamp now.
    pub fn distance_m(&self) -> &[f64] {
        &self.distance_m
    }

    /// When the first robot came within [`ARRIVAL_RADIUS_M`] of the lamp.
    pub fn first_arrival_s(&self) -> Option<f64> {
        self.arrived_s.iter().flatten().copied().reduce(f64::min)
    }
}
