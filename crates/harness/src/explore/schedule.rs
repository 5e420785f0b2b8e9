//! A fault schedule: what breaks, when and for how long, drawn from a seed or parsed from its
//! printed form (`T:kind:DUR,...`, seconds of world time), so a failing run can be rerun and
//! shrunk. World faults go to tb3-sim's [`FaultPlan`]; the others the runner applies to the
//! stack itself (kills, a stalled bus, clock jitter).

use std::fmt;
use std::str::FromStr;

use lightseek_tb3_sim::faults::{FaultKind as WorldFault, FaultPlan, FaultSpecError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::stack::Proc;

/// A bus topic whose deliveries a stall holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StallTopic {
    /// `light`: samples arrive late, then bunched.
    Light,
    /// `wheel_cmd`: the bridge hears no command.
    WheelCmd,
    /// `wheel_state`: the daemon hears no wheel state.
    WheelState,
}

/// What one injection breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// A fault of the simulated devices (tb3-sim's schedule): garbage, drop (lost samples),
    /// freeze, nan, disconnect (unplug and replug), reset, motor-crc, motor-silent.
    World(WorldFault),
    /// Light deliveries held for less than the sample timeout: late samples.
    Late,
    /// A topic's deliveries held for the duration, then released at once.
    Stall(StallTopic),
    /// A process killed (SIGKILL), restarted when the duration ends.
    Kill(Proc),
    /// Wake-ups and scheduler delays stretched by this factor for the duration.
    Jitter(u32),
}

impl Kind {
    /// The World faults the generator draws (the brief's list; wrong-id and status-error are
    /// tb3-sim's own tests').
    pub const WORLD: [WorldFault; 8] = [
        WorldFault::Garbage,
        WorldFault::Drop,
        WorldFault::Freeze,
        WorldFault::Nan,
        WorldFault::Disconnect,
        WorldFault::Reset,
        WorldFault::MotorCrc,
        WorldFault::MotorSilent,
    ];

    fn proc_name(p: Proc) -> &'static str {
        match p {
            Proc::World => "world",
            Proc::Driver => "driver",
            Proc::Daemon => "daemon",
            Proc::Bridge => "bridge",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Kind::World(k) => f.write_str(k.name()),
            Kind::Late => f.write_str("late"),
            Kind::Stall(StallTopic::Light) => f.write_str("stall-light"),
            Kind::Stall(StallTopic::WheelCmd) => f.write_str("stall-cmd"),
            Kind::Stall(StallTopic::WheelState) => f.write_str("stall-state"),
            Kind::Kill(p) => write!(f, "kill-{}", Kind::proc_name(*p)),
            Kind::Jitter(x) => write!(f, "jitter@{x}"),
        }
    }
}

impl FromStr for Kind {
    type Err = ();
    fn from_str(s: &str) -> Result<Self, ()> {
        Ok(match s {
            "late" => Kind::Late,
            "stall-light" => Kind::Stall(StallTopic::Light),
            "stall-cmd" => Kind::Stall(StallTopic::WheelCmd),
            "stall-state" => Kind::Stall(StallTopic::WheelState),
            "kill-driver" => Kind::Kill(Proc::Driver),
            "kill-daemon" => Kind::Kill(Proc::Daemon),
            "kill-bridge" => Kind::Kill(Proc::Bridge),
            _ => match s.strip_prefix("jitter@") {
                Some(x) => Kind::Jitter(x.parse().ok().filter(|x| *x >= 1).ok_or(())?),
                None => Kind::World(s.parse()?),
            },
        })
    }
}

/// One fault of a schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Injection {
    /// What breaks.
    pub kind: Kind,
    /// Start, seconds of world time (a whole millisecond, so the printed form is exact).
    pub start_s: f64,
    /// How long (0 only for `reset`).
    pub duration_s: f64,
}

impl Injection {
    /// The end, seconds of world time.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }
}

/// Every fault of a run, in start order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Schedule {
    /// The injections.
    pub items: Vec<Injection>,
}

/// Why a printed schedule was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// Not `T:kind:DUR` with T, DUR finite and >= 0.
    #[error("item {index} `{item}`: expected T:kind:DUR (seconds, >= 0), e.g. 5:kill-daemon:1.2")]
    Shape {
        /// 1-based item number.
        index: usize,
        /// The item.
        item: String,
    },
    /// No such kind.
    #[error(
        "item {index} `{item}`: unknown kind (world faults, late, stall-light, stall-cmd, stall-state, kill-driver, kill-daemon, kill-bridge, jitter@N)"
    )]
    Kind {
        /// 1-based item number.
        index: usize,
        /// The item.
        item: String,
    },
}

/// What the generator draws from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenOptions {
    /// The mission's length.
    pub duration_s: f64,
    /// No fault starts before this (the stack settles first).
    pub earliest_s: f64,
    /// Every fault ends this long before the mission does: the robot must seek again in it.
    pub quiet_tail_s: f64,
    /// At most this many faults per schedule (at least one).
    pub max_faults: usize,
}

impl GenOptions {
    /// Faults from 2 s to 15 s before the end, up to 6 of them.
    pub fn for_duration(duration_s: f64) -> Self {
        GenOptions { duration_s, earliest_s: 2.0, quiet_tail_s: 15.0, max_faults: 6 }
    }
}

/// Rounds to a whole millisecond.
fn ms(s: f64) -> f64 {
    (s * 1000.0).round() / 1000.0
}

impl Schedule {
    /// The schedule of `seed`: 1 to `max_faults` injections of random kinds, starts and
    /// durations (per kind: from shorter than the stack's timeouts to well past them).
    pub fn generate(seed: u64, opts: &GenOptions) -> Schedule {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6578_706c_6f72_6521);
        let latest_end = opts.duration_s - opts.quiet_tail_s;
        if latest_end <= opts.earliest_s {
            return Schedule::default();
        }
        let n = rng.random_range(1..=opts.max_faults.max(1));
        let mut items = Vec::with_capacity(n);
        for _ in 0..n {
            let kind = match rng.random_range(0..16_u32) {
                i @ 0..8 => Kind::World(Kind::WORLD[i as usize]),
                8 => Kind::Late,
                9 => Kind::Stall(StallTopic::Light),
                10 => Kind::Stall(StallTopic::WheelCmd),
                11 => Kind::Stall(StallTopic::WheelState),
                12 => Kind::Kill(Proc::Driver),
                13 => Kind::Kill(Proc::Daemon),
                14 => Kind::Kill(Proc::Bridge),
                _ => Kind::Jitter([5, 20, 50][rng.random_range(0..3)]),
            };
            let (lo, hi) = match kind {
                Kind::World(WorldFault::Reset) => (0.0, 0.0),
                Kind::World(WorldFault::Freeze) => (0.5, 8.0),
                Kind::World(WorldFault::Disconnect) => (0.2, 3.0),
                Kind::World(_) => (0.05, 1.5),
                Kind::Late => (0.005, 0.04),
                Kind::Stall(_) => (0.05, 1.0),
                Kind::Kill(_) => (0.1, 3.0),
                Kind::Jitter(_) => (0.5, 5.0),
            };
            let duration_s = ms(if hi > lo { rng.random_range(lo..hi) } else { lo });
            let last_start = (latest_end - duration_s).max(opts.earliest_s);
            let start_s = ms(rng.random_range(opts.earliest_s..=last_start));
            items.push(Injection { kind, start_s, duration_s });
        }
        let mut s = Schedule { items };
        s.sort();
        s
    }

    /// Parses the printed form (`T:kind:DUR,...`; empty: no faults).
    ///
    /// # Errors
    /// An item is not `T:kind:DUR` or names no known kind.
    pub fn parse(spec: &str) -> Result<Schedule, ScheduleError> {
        let mut items = Vec::new();
        for (i, item) in spec.split(',').map(str::trim).enumerate().filter(|(_, s)| !s.is_empty()) {
            let (index, owned) = (i + 1, item.to_owned());
            let parts: Vec<&str> = item.split(':').collect();
            let num = |t: &str| t.trim().parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0);
            let [t, kind, dur] = parts.as_slice() else {
                return Err(ScheduleError::Shape { index, item: owned });
            };
            let (Some(start_s), Some(duration_s)) = (num(t), num(dur)) else {
                return Err(ScheduleError::Shape { index, item: owned });
            };
            let kind = kind.trim().parse().map_err(|()| ScheduleError::Kind { index, item: owned })?;
            items.push(Injection { kind, start_s, duration_s });
        }
        let mut s = Schedule { items };
        s.sort();
        Ok(s)
    }

    fn sort(&mut self) {
        self.items.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
    }

    /// The world's part, as tb3-sim's plan.
    ///
    /// # Errors
    /// A world fault tb3-sim refuses (a zero duration other than `reset`).
    pub fn world_plan(&self) -> Result<FaultPlan, FaultSpecError> {
        let spec: Vec<String> = self
            .items
            .iter()
            .filter(|i| matches!(i.kind, Kind::World(_)))
            .map(|i| format!("{}:{}:{}", i.start_s, i.kind, i.duration_s))
            .collect();
        FaultPlan::parse(&spec.join(","))
    }

    /// When the last fault ends (0 without faults).
    pub fn last_end_s(&self) -> f64 {
        self.items.iter().map(Injection::end_s).fold(0.0, f64::max)
    }

    /// The schedule without item `i`.
    pub fn without(&self, i: usize) -> Schedule {
        let mut s = self.clone();
        if i < s.items.len() {
            s.items.remove(i);
        }
        s
    }
}

impl fmt::Display for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, i) in self.items.iter().enumerate() {
            if n > 0 {
                f.write_str(",")?;
            }
            write!(f, "{}:{}:{}", i.start_s, i.kind, i.duration_s)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_printed_form_parses_back_to_the_same_schedule() {
        let opts = GenOptions::for_duration(60.0);
        for seed in 0..200 {
            let s = Schedule::generate(seed, &opts);
            assert!(!s.items.is_empty() && s.items.len() <= 6);
            assert!(s.last_end_s() <= 45.0 + 1e-9, "{s}");
            assert!(s.items.iter().all(|i| i.start_s >= 2.0));
            assert_eq!(Schedule::parse(&s.to_string()).unwrap(), s, "seed {seed}: {s}");
            assert!(s.world_plan().is_ok(), "{s}");
        }
    }

    #[test]
    fn every_kind_has_a_name_that_parses_back() {
        let mut kinds: Vec<Kind> = Kind::WORLD.iter().map(|k| Kind::World(*k)).collect();
        kinds.extend([Kind::Late, Kind::Jitter(20), Kind::Kill(Proc::Bridge), Kind::Stall(StallTopic::WheelState)]);
        for k in kinds {
            assert_eq!(k.to_string().parse::<Kind>(), Ok(k));
        }
        assert!(Schedule::parse("1:bogus:2").is_err());
        assert!(Schedule::parse("1:jitter@0:2").is_err());
        assert_eq!(Schedule::parse("").unwrap(), Schedule::default());
    }
}
