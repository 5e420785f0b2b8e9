//! One explored mission: the preset's stack with the seed's world, heading and latencies, the
//! schedule's world faults handed to tb3-sim and the rest applied to the stack at their
//! times (kills and restarts, a held topic, clock jitter), a systemd-like supervisor that
//! restarts a process that exited by itself after `RestartSec=1s` (deploy/systemd), and the
//! [`Checker`] after every step.

use lightseek_sim::{Preset, RunOptions};
use lightseek_tb3::MotorKind;
use lightseek_tb3_sim::faults::FaultSpecError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::invariants::{Bounds, Checker, Violation};
use super::schedule::{GenOptions, Kind, Schedule, StallTopic};
use crate::mission::{MissionError, MissionOptions, prepared, stack_config};
use crate::stack::{LatencyKind, Proc, START_NS, Stack, StackError};

/// The units' `RestartSec` (deploy/systemd/*.service).
pub const RESTART_NS: u64 = 1_000_000_000;

/// Why a mission could not be explored (not a violation: the run itself failed).
#[derive(Debug, thiserror::Error)]
pub enum ExploreError {
    /// The preset or a process's configuration was refused.
    #[error(transparent)]
    Mission(#[from] MissionError),
    /// tb3-sim refused the schedule's world faults.
    #[error("schedule: {0}")]
    Schedule(#[from] FaultSpecError),
    /// An emulator failed (a bug in the emulator, not in the stack).
    #[error(transparent)]
    Stack(#[from] StackError),
}

/// What one mission showed.
#[derive(Debug, Clone)]
pub struct Verdict {
    /// The seed (world noise, start heading, latencies and, unless given, the schedule).
    pub seed: u64,
    /// The faults it ran with.
    pub schedule: Schedule,
    /// The invariants it broke (the first violation of each).
    pub violations: Vec<Violation>,
    /// Invariant evaluations, per invariant ([`super::Invariant::ALL`] order).
    pub checks: [u64; 5],
    /// Counter checks dropped because another fault hid their evidence (or the run ended first).
    pub voided: u64,
    /// Polls of the stack's loops.
    pub polls: u64,
    /// Processes the supervisor restarted after they exited by themselves.
    pub restarts: u64,
}

impl Verdict {
    /// True if no invariant broke.
    pub fn passed(&self) -> bool {
        self.violations.is_empty()
    }

    /// Invariant evaluations in all.
    pub fn total_checks(&self) -> u64 {
        self.checks.iter().sum()
    }
}

/// Which missions an exploration runs.
#[derive(Debug, Clone)]
pub struct Explorer {
    /// The scenario (a TB3 preset).
    pub preset: Preset,
    /// The motor path; the preset's, or the OpenCR.
    pub motor: Option<MotorKind>,
    /// Mission length.
    pub duration_s: f64,
    /// Which latencies the stack draws.
    pub latency: LatencyKind,
    /// How schedules are drawn.
    pub generate: GenOptions,
    /// Replaces [`Bounds::found_radius_m`] (a stricter judge, e.g. to test the judging).
    pub found_radius_m: Option<f64>,
}

/// An action of the schedule on the stack.
#[derive(Debug, Clone, Copy)]
enum Act {
    Kill(Proc),
    Start(Proc),
    Hold(StallTopic, u64),
    Jitter,
}

fn at_ns(t_s: f64) -> u64 {
    START_NS + (t_s.max(0.0) * 1e9).round() as u64
}

impl Explorer {
    /// Missions of `duration_s` on `preset`, schedules drawn for that length.
    pub fn new(preset: Preset, duration_s: f64) -> Explorer {
        Explorer {
            preset,
            motor: None,
            duration_s,
            latency: LatencyKind::Measured,
            generate: GenOptions::for_duration(duration_s),
            found_radius_m: None,
        }
    }

    /// The schedule of `seed`.
    pub fn schedule(&self, seed: u64) -> Schedule {
        Schedule::generate(seed, &self.generate)
    }

    /// The start heading of `seed` (a whole milliradian in [-pi, pi)).
    pub fn heading_rad(seed: u64) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6865_6164_696e_6721);
        (rng.random_range(-std::f64::consts::PI..std::f64::consts::PI) * 1000.0).round() / 1000.0
    }

    /// Runs `seed` with its own schedule.
    ///
    /// # Errors
    /// The mission could not run (configuration, emulator).
    pub fn run_seed(&self, seed: u64) -> Result<Verdict, ExploreError> {
        self.run(seed, &self.schedule(seed))
    }

    /// Runs `seed` with `schedule` (a shrunk or hand-written one), checking after every step.
    ///
    /// # Errors
    /// The mission could not run (configuration, emulator).
    pub fn run(&self, seed: u64, schedule: &Schedule) -> Result<Verdict, ExploreError> {
        self.run_with(seed, schedule, |_, _| {})
    }

    /// As [`Self::run`], with `each_step` called after every step's checks (a test's own judge).
    ///
    /// # Errors
    /// The mission could not run (configuration, emulator).
    pub fn run_with(
        &self,
        seed: u64,
        schedule: &Schedule,
        mut each_step: impl FnMut(&Stack, &mut Checker),
    ) -> Result<Verdict, ExploreError> {
        let opts = RunOptions {
            duration_s: Some(self.duration_s),
            seed: Some(seed),
            heading_rad: Some(Self::heading_rad(seed)),
            ..RunOptions::default()
        };
        let preset = prepared(&self.preset, &opts);
        let mission = MissionOptions {
            stack_seed: seed,
            latency: self.latency,
            faults: schedule.world_plan()?,
            motor: self.motor,
        };
        let cfg = stack_config(&preset, &mission)?;
        let mut bounds = Bounds::for_stack(&cfg);
        if let Some(r) = self.found_radius_m {
            bounds.found_radius_m = r;
        }
        let mut stack = Stack::new(cfg)?;
        let mut checker = Checker::new(&stack, bounds, schedule, self.duration_s);
        let mut acts = actions(schedule);
        let mut next_act = 0;
        let mut killed = [false; 4];
        let mut restart_at: [Option<u64>; 4] = [None; 4];
        let mut restarts = 0;
        while let Some(next) = stack.next_ns() {
            let act = acts.get(next_act).filter(|(t, _)| *t <= next).copied();
            let restart = restart_at.iter().enumerate().filter_map(|(i, t)| t.map(|t| (t, i))).min();
            let restart = restart.filter(|(t, _)| *t <= next && act.is_none_or(|(ta, _)| *t < ta));
            if let Some((t, i)) = restart {
                stack.clock().advance_to(t);
                restart_at[i] = None;
                let p = Proc::ALL[i];
                if !stack.is_running(p) && !killed[i] {
                    stack.start(p);
                    checker.restarted(p, stack.now_ns());
                    restarts += 1;
                }
                continue;
            }
            if let Some((t, a)) = act {
                stack.clock().advance_to(t);
                next_act += 1;
                apply(&mut stack, a, schedule, &mut killed, &mut restart_at);
                continue;
            }
            stack.step()?;
            checker.after_step(&stack);
            each_step(&stack, &mut checker);
            for p in [Proc::Driver, Proc::Daemon, Proc::Bridge] {
                let i = p as usize;
                if !killed[i] && !stack.is_running(p) && restart_at[i].is_none() {
                    restart_at[i] = Some(stack.now_ns() + RESTART_NS);
                }
            }
        }
        acts.clear();
        let polls = stack.polls();
        let (violations, checks, voided) = checker.finish();
        Ok(Verdict { seed, schedule: schedule.clone(), violations, checks, voided, polls, restarts })
    }
}

/// The schedule's stack-side actions, in time order.
fn actions(schedule: &Schedule) -> Vec<(u64, Act)> {
    let mut acts = Vec::new();
    for inj in &schedule.items {
        let (from, to) = (at_ns(inj.start_s), at_ns(inj.end_s()));
        match inj.kind {
            Kind::World(_) => {}
            Kind::Late => acts.push((from, Act::Hold(StallTopic::Light, to))),
            Kind::Stall(topic) => acts.push((from, Act::Hold(topic, to))),
            Kind::Kill(p) => {
                acts.push((from, Act::Kill(p)));
                acts.push((to, Act::Start(p)));
            }
            Kind::Jitter(_) => {
                acts.push((from, Act::Jitter));
                acts.push((to, Act::Jitter));
            }
        }
    }
    // Stable: a restart and a kill at the same time keep the schedule's order.
    acts.sort_by_key(|(t, _)| *t);
    acts
}

fn apply(stack: &mut Stack, act: Act, schedule: &Schedule, killed: &mut [bool; 4], restart_at: &mut [Option<u64>; 4]) {
    let now = stack.now_ns();
    match act {
        Act::Kill(p) => {
            // Overlapping kills of one process: the first kills, the last restarts.
            let i = p as usize;
            stack.kill(p);
            killed[i] = true;
            restart_at[i] = None;
        }
        Act::Start(p) => {
            let i = p as usize;
            let still_killed = schedule
                .items
                .iter()
                .any(|o| o.kind == Kind::Kill(p) && at_ns(o.start_s) < now && at_ns(o.end_s()) > now);
            if !still_killed {
                killed[i] = false;
                if !stack.is_running(p) {
                    stack.start(p);
                }
            }
        }
        Act::Hold(topic, until) => {
            let mut b = stack.bus().borrow_mut();
            match topic {
                StallTopic::Light => b.light.hold_until(now, until),
                StallTopic::WheelCmd => b.wheel_cmd.hold_until(now, until),
                StallTopic::WheelState => b.wheel_state.hold_until(now, until),
            }
        }
        Act::Jitter => {
            let t_s = now.saturating_sub(START_NS) as f64 * 1e-9;
            let scale = schedule
                .items
                .iter()
                .filter(|o| o.start_s <= t_s + 1e-12 && t_s < o.end_s() - 1e-12)
                .filter_map(|o| match o.kind {
                    Kind::Jitter(x) => Some(f64::from(x)),
                    _ => None,
                })
                .fold(1.0, f64::max);
            stack.set_jitter_scale(scale);
        }
    }
}
