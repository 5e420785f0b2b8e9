//! The fleet's separation judged at common instants: each robot's world steps on its own
//! clock, so its poses are kept by physics step and the separation is recorded at a step
//! once every robot has reached it (a robot whose world caught up several steps in one poll
//! has only its last one; such a step is skipped).

use std::collections::VecDeque;

use lightseek_world::fleet::Separation;
use lightseek_world::{Pose, World};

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
        }
        self.judge();
    }

    fn judge(&mut self) {
        while self.pending.iter().all(|q| q.back().is_some_and(|(s, ..)| *s >= self.next_step)) {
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
}
