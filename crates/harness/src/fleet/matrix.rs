//! Issue 26's fleet matrix (item 5): three robots from a line or a triangle 3 m from the
//! lamp, over headings, lamp heights, noise and seeds, each run linked (with or without a link
//! cut) and alone (the same robots, nothing between them), judged from the worlds' truth.

use std::f64::consts::TAU;

use lightseek_sim::Preset;
use lightseek_world::{Field, InverseSquareField};

use crate::fleet::{Fleet, LinkCut, LinkOptions, fleet_setups, load_fleet};
use crate::mission::{MissionError, MissionOptions};
use crate::stack::LatencyKind;

/// "Every robot within 0.5 m of the lamp".
pub const SETTLED_RADIUS_M: f64 = 0.5;
/// The fleet's horizon.
pub const HORIZON_S: f64 = 60.0;
/// A robot that moved less than this in [`STILL_WINDOW_S`] stood still.
pub const STILL_MOVE_M: f64 = 0.02;
/// See [`STILL_MOVE_M`].
pub const STILL_WINDOW_S: f64 = 5.0;

/// The start formation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formation {
    /// `presets/fleet/line-3.toml`.
    Line,
    /// `presets/fleet/triangle-3.toml`.
    Triangle,
}

impl Formation {
    /// The fleet file.
    pub fn file(self) -> &'static str {
        match self {
            Formation::Line => "line-3",
            Formation::Triangle => "triangle-3",
        }
    }
}

/// What passes between the robots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkMode {
    /// Nothing: each robot seeks alone.
    Alone,
    /// The link, never cut.
    Linked,
    /// The link cut for this long (`None`: for good) at a time drawn from the seed in
    /// [5 s, 40 s].
    Cut(Option<u64>),
}

impl LinkMode {
    /// A short name for tables.
    pub fn name(self) -> &'static str {
        match self {
            LinkMode::Alone => "alone",
            LinkMode::Linked => "linked",
            LinkMode::Cut(Some(1_000_000_000)) => "cut 1 s",
            LinkMode::Cut(Some(10_000_000_000)) => "cut 10 s",
            LinkMode::Cut(Some(_)) => "cut",
            LinkMode::Cut(None) => "cut for good",
        }
    }
}

/// One fleet run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetRun {
    /// The start formation.
    pub formation: Formation,
    /// Every robot's start heading (the formation's files face the lamp: pi).
    pub heading_rad: f64,
    /// Lamp height.
    pub height_m: f64,
    /// Relative noise.
    pub noise_rel: f64,
    /// Absolute noise floor, lx.
    pub noise_abs_lx: f64,
    /// The fleet's seed.
    pub seed: u64,
    /// The link.
    pub mode: LinkMode,
}

/// What a fleet run did, from the worlds' truth.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetOutcome {
    /// The run.
    pub run: FleetRun,
    /// When the first robot came within 0.10 m of the lamp.
    pub first_arrival_s: Option<f64>,
    /// Per robot.
    pub arrived_s: Vec<Option<f64>>,
    /// Distances to the lamp at the end.
    pub final_distance_m: Vec<f64>,
    /// The first whole second from which every robot stayed within 0.5 m to the end.
    pub settled_s: Option<f64>,
    /// The smallest distance between two sensor points.
    pub min_sensor_m: f64,
    /// The smallest clearance between two bodies (negative: they overlapped).
    pub min_clearance_m: f64,
    /// Body contacts.
    pub contacts: u64,
    /// The longest any robot stood still farther than 0.5 m from the lamp.
    pub longest_still_far_s: f64,
    /// The largest distance to the lamp any robot reached after 10 s.
    pub max_distance_after_10s_m: f64,
    /// The cut, if any.
    pub cut: Option<LinkCut>,
}

/// The matrix's axes.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetAxes {
    /// Formations.
    pub formations: Vec<Formation>,
    /// Headings (all robots alike).
    pub headings_rad: Vec<f64>,
    /// Lamp heights.
    pub heights_m: Vec<f64>,
    /// (relative noise, absolute floor) pairs.
    pub noise: Vec<(f64, f64)>,
    /// Seeds.
    pub seeds: Vec<u64>,
}

impl FleetAxes {
    /// Issue 26's matrix: 2 formations x 5 headings x 3 lamps x 3 noise corners x 3 seeds.
    pub fn full() -> Self {
        FleetAxes {
            formations: vec![Formation::Line, Formation::Triangle],
            headings_rad: (0..5).map(|i| TAU * f64::from(i) / 5.0).collect(),
            heights_m: vec![0.3, 0.5, 0.8],
            noise: vec![(0.01, 0.0), (0.02, 5.0), (0.03, 10.0)],
            seeds: vec![1, 2, 3],
        }
    }

    /// Every scenario in a fixed order, with `mode`.
    pub fn runs(&self, mode: LinkMode) -> Vec<FleetRun> {
        let mut v = Vec::new();
        for &formation in &self.formations {
            for &heading_rad in &self.headings_rad {
                for &height_m in &self.heights_m {
                    for &(noise_rel, noise_abs_lx) in &self.noise {
                        for &seed in &self.seeds {
                            v.push(FleetRun { formation, heading_rad, height_m, noise_rel, noise_abs_lx, seed, mode });
                        }
                    }
                }
            }
        }
        v
    }
}

/// `base` (the fleet files' `tb3`, prepared) with the run's lamp height and noise, for 60 s.
fn scenario(base: &Preset, run: &FleetRun) -> Result<Preset, MissionError> {
    let mut p = base.clone();
    p.duration_s = HORIZON_S;
    let Field::InverseSquare(lamp) = &p.world.field else {
        return Err(base.invalid("world.field.kind", "the fleet matrix needs an inverse-square lamp".into()).into());
    };
    let fraction = lamp.ambient / lamp.peak_lx();
    let lamp = InverseSquareField::from_peak(lamp.peak_lx(), fraction, run.height_m, lamp.source.clone())
        .map_err(|e| base.world_error(e.within("field")))?;
    p.world.field = Field::InverseSquare(lamp);
    p.world.sensor.noise_rel = run.noise_rel;
    p.world.sensor.noise_abs = run.noise_abs_lx;
    Ok(p)
}

/// The cut a run's seed and scenario draw, if its mode has one.
pub fn cut_of(run: &FleetRun) -> Option<LinkCut> {
    match run.mode {
        LinkMode::Cut(for_ns) => {
            let key = run.seed ^ (run.heading_rad.to_bits() >> 7) ^ run.height_m.to_bits() ^ run.noise_rel.to_bits();
            Some(LinkCut::drawn(key, 5_000_000_000, 40_000_000_000, for_ns))
        }
        _ => None,
    }
}

/// Runs one fleet scenario on `base` to its end.
///
/// # Errors
/// The preset or a fleet file is refused, or an emulator fails.
pub fn run_fleet(base: &Preset, run: &FleetRun) -> Result<FleetOutcome, MissionError> {
    let preset = scenario(base, run)?;
    let mut file = load_fleet(run.formation.file())
        .map_err(|e| MissionError::Config { process: "fleet", message: e.to_string() })?;
    file.seed = run.seed;
    file.duration_s = Some(HORIZON_S);
    for r in &mut file.robots {
        r.heading_deg = run.heading_rad.to_degrees();
    }
    let mission = MissionOptions { latency: LatencyKind::Measured, ..MissionOptions::default() };
    let setups = fleet_setups(&preset, &file, &mission)?;
    let cut = cut_of(run);
    let mut fleet = match run.mode {
        LinkMode::Alone => Fleet::new(setups)?,
        _ => Fleet::linked(setups, LinkOptions { cut, ..LinkOptions::wifi(run.seed) })?,
    };
    let n = fleet.robots().len();
    let start_ns = fleet.robots().first().map_or(0, |r| r.stack().now_ns());
    // Sampled every 0.5 s: where each sensor is, for standing still and settling.
    let step_ns = 500_000_000;
    let mut samples: Vec<Vec<([f64; 2], f64)>> = vec![Vec::new(); n];
    let mut t = start_ns;
    while fleet.next_ns().is_some() {
        t += step_ns;
        fleet.run_until(t)?;
        for (i, r) in fleet.robots().iter().enumerate() {
            let w = r.stack().world();
            let world = w.node().world();
            let s = world.plant().sensor_point();
            let d = (s - world.field().source(world.time_s())).norm();
            samples[i].push(([s.x, s.y], d));
        }
    }
    let per_s = 1e9 / step_ns as f64;
    let window = (STILL_WINDOW_S * per_s) as usize;
    let mut longest_still_far_s: f64 = 0.0;
    let mut max_distance_after_10s_m: f64 = 0.0;
    let mut settled_from: Option<usize> = None;
    let len = samples.iter().map(Vec::len).min().unwrap_or(0);
    for k in 0..len {
        let all_in = samples.iter().all(|s| s[k].1 <= SETTLED_RADIUS_M);
        match (all_in, settled_from) {
            (true, None) => settled_from = Some(k),
            (false, _) => settled_from = None,
            _ => {}
        }
    }
    for s in &samples {
        let mut still_since: Option<usize> = None;
        for k in 0..s.len() {
            if k as f64 / per_s >= 10.0 {
                max_distance_after_10s_m = max_distance_after_10s_m.max(s[k].1);
            }
            let moved = k >= window && {
                let (a, b) = (s[k - window].0, s[k].0);
                (a[0] - b[0]).hypot(a[1] - b[1]) >= STILL_MOVE_M
            };
            if k < window || moved || s[k].1 <= SETTLED_RADIUS_M {
                still_since = None;
            } else {
                let from = *still_since.get_or_insert(k - window);
                longest_still_far_s = longest_still_far_s.max((k - from) as f64 / per_s);
            }
        }
    }
    let t = fleet.truth();
    let sep = fleet.separation();
    Ok(FleetOutcome {
        run: *run,
        first_arrival_s: t.first_arrival_s(),
        arrived_s: t.arrived_s().to_vec(),
        final_distance_m: t.distance_m().to_vec(),
        settled_s: settled_from.map(|k| (k + 1) as f64 / per_s),
        min_sensor_m: sep.min_sensor().map_or(f64::INFINITY, |p| p.distance_m),
        min_clearance_m: sep.min_clearance().map_or(f64::INFINITY, |p| p.distance_m),
        contacts: sep.contacts(),
        longest_still_far_s,
        max_distance_after_10s_m,
        cut,
    })
}
