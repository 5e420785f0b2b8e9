//! The evaluation matrix (issue 12): every design runs the same set of TB3 scenarios -
//! starts 1, 2, 3 m from the lamp x 5 headings, lamp 0.3, 0.5, 0.8 m high (5 % ambient),
//! relative noise 1, 2, 3 % plus an absolute floor of 0, 5, 10 lx, actuator lag 50, 100,
//! 150 ms, 3 noise seeds, both motor paths' command resolution - over a 120 s horizon, in
//! parallel, and is judged per design and per condition.
//!
//! What is run (docs/tuning-tb3.md, "The evaluation matrix"): the full factorial of distance
//! x heading x height x relative noise x floor x lag x seed (3645 runs per design); the motor
//! path alternates with the parity of heading index + seed index, so every cell of the other
//! five axes sees both paths (8 and 7 of its 15 heading x seed runs) and each path covers
//! every level of every axis. `MotorRule::Every` runs both paths on every run instead
//! (7290). `--quick` is distance x heading x height at two corners, (1 %, 5 lx, 50 ms) and
//! (3 %, 10 lx, 150 ms), seed 1: 90 runs.
//!
//! `--extended` (issue 25) adds a 15 lx floor, so the filter's assumption of `tb3` (1 % +
//! 5 lx) is met at 1x, 2x and 3x in both parts, and a bright room (ambient 20 % of the peak)
//! beside the 5 %: 3 x 5 x 3 x 3 x 4 x 3 x 3 x 2 = 9720 runs per design.
//!
//! Everything else comes from the base preset: the sensor's quantisation, rate, latency and
//! ambient drift, the lamp's peak (held at the preset's peak under the lamp whatever its
//! height, the axis's fraction of it ambient), the controller (never changed across runs).

use std::f64::consts::TAU;

use lightseek_core::Design;
use lightseek_msg::TelemetryFlags;
use lightseek_tb3::MotorKind;
use lightseek_world::{Field, InverseSquareField, PlantConfig, PoseReference};
use rayon::prelude::*;
use serde::Serialize;

use crate::metrics::peak_to_peak;
use crate::preset::{Preset, PresetError};
use crate::run::{RunOptions, TickRecord};
use crate::runner::Runner;
use crate::sweep::median;
use crate::trace::TraceRow;

/// Width of one bin of the pooled direction-error histogram.
pub const DIR_BIN_DEG: f64 = 10.0;
/// Bins over 0..180 degrees.
pub const DIR_BINS: usize = 18;
/// Issue 25's "stands still within 0.05 m once found".
pub const STILL_RADIUS_M: f64 = 0.05;

/// How the motor path is assigned when the matrix has more than one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotorRule {
    /// Path `(heading index + seed index) mod n`: a covering design, one run per cell.
    Alternate,
    /// Every path on every cell (full factorial, twice the runs with two paths).
    Every,
}

/// The levels of each axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Axes {
    /// Sensor start distances from the lamp's floor point.
    pub distances_m: Vec<f64>,
    /// True start headings (0: facing away from the lamp).
    pub headings_rad: Vec<f64>,
    /// Lamp heights above the floor.
    pub heights_m: Vec<f64>,
    /// Ambient levels, each a fraction of the peak under the lamp.
    pub ambient_fractions: Vec<f64>,
    /// Relative noise std (0.01 = 1 %).
    pub noise_rel: Vec<f64>,
    /// Absolute noise floor std, lx.
    pub noise_abs_lx: Vec<f64>,
    /// First-order actuator lag time constants.
    pub lags_s: Vec<f64>,
    /// Sensor noise seeds.
    pub seeds: Vec<u64>,
    /// Motor paths (command resolution the wheels see).
    pub motors: Vec<MotorKind>,
    /// How the motor paths are spread over the runs.
    pub motor_rule: MotorRule,
    /// Corners (noise_rel, noise_abs_lx, lag_s) replacing the noise x floor x lag product
    /// (the quick subset); empty: the full product.
    pub corners: Vec<[f64; 3]>,
    /// Simulated seconds per run.
    pub horizon_s: f64,
}

fn headings(n: usize) -> Vec<f64> {
    (0..n.max(1)).map(|i| TAU * i as f64 / n.max(1) as f64).collect()
}

impl Axes {
    /// The matrix: 3645 runs per design.
    pub fn full() -> Axes {
        Axes {
            distances_m: vec![1.0, 2.0, 3.0],
            headings_rad: headings(5),
            heights_m: vec![0.3, 0.5, 0.8],
            ambient_fractions: vec![0.05],
            noise_rel: vec![0.01, 0.02, 0.03],
            noise_abs_lx: vec![0.0, 5.0, 10.0],
            lags_s: vec![0.05, 0.10, 0.15],
            seeds: vec![1, 2, 3],
            motors: MotorKind::ALL.to_vec(),
            motor_rule: MotorRule::Alternate,
            corners: Vec::new(),
            horizon_s: 120.0,
        }
    }

    /// Issue 25's matrix: the full one with a 15 lx floor (3x the filter's 5 lx, beside
    /// 3 % = 3x its 1 %) and a bright room (ambient 20 % of the peak): 9720 runs per design.
    pub fn extended() -> Axes {
        Axes { noise_abs_lx: vec![0.0, 5.0, 10.0, 15.0], ambient_fractions: vec![0.05, 0.20], ..Axes::full() }
    }

    /// The tuning loop's subset: 90 runs per design.
    pub fn quick() -> Axes {
        Axes { seeds: vec![1], corners: vec![[0.01, 5.0, 0.05], [0.03, 10.0, 0.15]], ..Axes::full() }
    }

    /// `n` headings evenly around the circle.
    pub fn set_headings(&mut self, n: usize) {
        self.headings_rad = headings(n);
    }

    /// Every run, in a fixed order.
    pub fn specs(&self) -> Vec<RunSpec> {
        let corners: Vec<[f64; 3]> = if self.corners.is_empty() {
            let mut v = Vec::new();
            for &r in &self.noise_rel {
                for &a in &self.noise_abs_lx {
                    for &l in &self.lags_s {
                        v.push([r, a, l]);
                    }
                }
            }
            v
        } else {
            self.corners.clone()
        };
        let mut out = Vec::new();
        for &distance_m in &self.distances_m {
            for (heading_index, &heading_rad) in self.headings_rad.iter().enumerate() {
                for &height_m in &self.heights_m {
                    for (&ambient_fraction, &[noise_rel, noise_abs_lx, lag_s]) in
                        self.ambient_fractions.iter().flat_map(|a| corners.iter().map(move |c| (a, c)))
                    {
                        for (seed_index, &seed) in self.seeds.iter().enumerate() {
                            let motors: Vec<MotorKind> = match self.motor_rule {
                                MotorRule::Every => self.motors.clone(),
                                MotorRule::Alternate => self
                                    .motors
                                    .get((heading_index + seed_index) % self.motors.len().max(1))
                                    .copied()
                                    .into_iter()
                                    .collect(),
                            };
                            for motor in motors {
                                out.push(RunSpec {
                                    distance_m,
                                    heading_rad,
                                    heading_index,
                                    height_m,
                                    ambient_fraction,
                                    noise_rel,
                                    noise_abs_lx,
                                    lag_s,
                                    seed,
                                    motor,
                                });
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// What is run, in one sentence for a person.
    pub fn describe(&self) -> String {
        let list = |v: &[f64], scale: f64, unit: &str| {
            v.iter().map(|x| format!("{}", (x * scale * 1000.0).round() / 1000.0)).collect::<Vec<_>>().join(", ") + unit
        };
        let noise = if self.corners.is_empty() {
            format!(
                "noise {} x floor {} x lag {}",
                list(&self.noise_rel, 100.0, " %"),
                list(&self.noise_abs_lx, 1.0, " lx"),
                list(&self.lags_s, 1000.0, " ms")
            )
        } else {
            let c: Vec<String> = self
                .corners
                .iter()
                .map(|[r, a, l]| format!("({} %, {} lx, {} ms)", r * 100.0, a, (l * 1000.0).round()))
                .collect();
            format!("corners {}", c.join(", "))
        };
        let motors: Vec<&str> = self.motors.iter().map(|m| m.name()).collect();
        format!(
            "starts {} x {} headings x lamp {} high x ambient {} of the peak x {} x {} seeds; motor {} ({}); {} s horizon: {} runs",
            list(&self.distances_m, 1.0, " m"),
            self.headings_rad.len(),
            list(&self.heights_m, 1.0, " m"),
            list(&self.ambient_fractions, 100.0, " %"),
            noise,
            self.seeds.len(),
            motors.join("/"),
            match self.motor_rule {
                MotorRule::Alternate => "alternating with heading + seed",
                MotorRule::Every => "every run on each",
            },
            self.horizon_s,
            self.specs().len()
        )
    }
}

/// One scenario of the matrix.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunSpec {
    /// Sensor start distance from the lamp's floor point.
    pub distance_m: f64,
    /// True start heading.
    pub heading_rad: f64,
    /// Index of the heading in the axis.
    pub heading_index: usize,
    /// Lamp height.
    pub height_m: f64,
    /// Ambient as a fraction of the peak under the lamp.
    pub ambient_fraction: f64,
    /// Relative noise std.
    pub noise_rel: f64,
    /// Absolute noise floor std, lx.
    pub noise_abs_lx: f64,
    /// Actuator lag.
    pub lag_s: f64,
    /// Noise seed.
    pub seed: u64,
    /// Motor path.
    pub motor: MotorKind,
}

impl RunSpec {
    /// The base preset set up for this scenario. The start is `distance_m` along +x from the
    /// lamp's floor point at t = 0; the lamp keeps the base preset's peak under it.
    pub fn apply(&self, base: &Preset, horizon_s: f64) -> Result<Preset, PresetError> {
        let mut p = base.clone();
        p.duration_s = horizon_s;
        p.motor = Some(self.motor);
        let Field::InverseSquare(lamp) = &p.world.field else {
            return Err(base.invalid("world.field.kind", "the matrix needs an inverse-square lamp".into()));
        };
        let source = lamp.source.clone();
        let origin = source.position(0.0);
        let lamp = InverseSquareField::from_peak(lamp.peak_lx(), self.ambient_fraction, self.height_m, source)
            .map_err(|e| base.world_error(e.within("field")))?;
        p.world.field = Field::InverseSquare(lamp);
        let PlantConfig::Tb3 { x_m, y_m, theta_rad, reference, params } = &mut p.world.plant else {
            return Err(base.invalid("world.plant.kind", "the matrix needs the tb3 plant".into()));
        };
        *x_m = origin.x + self.distance_m;
        *y_m = origin.y;
        *theta_rad = self.heading_rad;
        *reference = PoseReference::Sensor;
        params.lag_tau_s = self.lag_s;
        p.world.sensor.noise_rel = self.noise_rel;
        p.world.sensor.noise_abs = self.noise_abs_lx;
        p.world.sensor.seed = self.seed;
        Ok(p)
    }
}

/// A design to judge: a preset and the design it runs.
#[derive(Debug, Clone)]
pub struct Entry {
    /// Its name in tables, JSON and figures.
    pub label: String,
    /// The preset (its `[controller]` is the design's), its design set.
    pub preset: Preset,
}

impl Entry {
    /// `preset` running `design` (its own if none), labelled `design` or `preset/design`.
    pub fn new(preset: &Preset, design: Option<Design>, with_preset_name: bool) -> Entry {
        let mut p = preset.clone();
        if let Some(d) = design {
            p.controller.esc.design = d;
        }
        let d = p.controller.esc.design;
        let label = if with_preset_name { format!("{}/{d}", p.name) } else { d.to_string() };
        Entry { label, preset: p }
    }
}

/// How one run went.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RunOutcome {
    /// Index of the design in the matrix's entries.
    pub entry: usize,
    /// The scenario.
    pub spec: RunSpec,
    /// Time from which the sensor stays within the radius to the end; `None`: never.
    pub settle_s: Option<f64>,
    /// Sensor-to-lamp distance at the end.
    pub final_distance_m: f64,
    /// Residual motion: the larger peak-to-peak of x and y over the last 10 s.
    pub residual_ptp_m: f64,
    /// Largest demand over the robot's limits.
    pub peak_demand_ratio: f64,
    /// Median angle between the gradient estimate and the true gradient of the objective at
    /// the sensor, over the recorded rows outside the radius; `None` if there were none.
    pub dir_err_median_deg: Option<f64>,
    /// 90th percentile of the same angle.
    pub dir_err_p90_deg: Option<f64>,
    /// When the controller first reported it found the source (`SOURCE_FOUND`); `None`:
    /// never.
    pub found_s: Option<f64>,
    /// It reports found on the last tick.
    pub found_at_end: bool,
    /// The farthest the sensor was from the lamp on a recorded row while reporting found.
    pub found_max_distance_m: Option<f64>,
    /// Found at the end: the farthest from the lamp since it last began reporting found (how
    /// still and how close it stands once found); `None` if not found at the end.
    pub found_end_max_distance_m: Option<f64>,
    /// Found at the end: the farthest from the lamp since it *first* reported found (a resume
    /// and a second find in between count against it); `None` if not found at the end. What
    /// "stands still within 0.05 m once found" judges.
    pub found_first_end_max_distance_m: Option<f64>,
    /// Times it stopped reporting found after it had (resumes).
    pub found_releases: u32,
    /// Ticks that stopped the robot on stale or frozen light input (the start's first tick,
    /// before any sample, included).
    pub stale_ticks: u64,
    /// Times the input went stale after it had been fresh (a timeout or a frozen reading).
    pub stale_stops: u32,
    /// The angles' counts in [`DIR_BINS`] bins of [`DIR_BIN_DEG`].
    #[serde(skip)]
    pub dir_hist: [u32; DIR_BINS],
}

/// Angle in degrees between the row's gradient estimate and the true gradient; `None` when
/// either is zero or not finite (no direction to compare).
///
/// The estimate lives in the controller's frame: on the TB3 its odometry, which starts at
/// heading 0 whatever the true heading, so the world's frame is the odometry's turned by the
/// true start heading `frame_rad` (exact for the simulated plant, whose wheels do not slip,
/// up to the encoders' quantisation); the truth is in the world's frame.
pub fn direction_error_deg(r: &TraceRow, frame_rad: f64) -> Option<f64> {
    let (sin, cos) = frame_rad.sin_cos();
    let (ex, ey) = (cos * r.grad_x - sin * r.grad_y, sin * r.grad_x + cos * r.grad_y);
    let (tx, ty) = (r.true_grad_x, r.true_grad_y);
    let (ne, nt) = (ex.hypot(ey), tx.hypot(ty));
    if !(ne.is_finite() && nt.is_finite()) || ne == 0.0 || nt == 0.0 {
        return None;
    }
    let cos = ((ex * tx + ey * ty) / (ne * nt)).clamp(-1.0, 1.0);
    Some(cos.acos().to_degrees())
}

fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted.get(i).copied()
}

/// Runs one scenario of one design.
pub fn run_one(
    runner: &dyn Runner,
    entry_index: usize,
    entry: &Entry,
    spec: &RunSpec,
    axes: &Axes,
) -> Result<RunOutcome, PresetError> {
    let preset = spec.apply(&entry.preset, axes.horizon_s)?;
    let mut found: Vec<bool> = Vec::with_capacity((axes.horizon_s / preset.controller.dt_s) as usize + 2);
    let mut stale_stops = 0_u32;
    let opts = RunOptions { record_every: 10, ..RunOptions::default() };
    let r = runner.run_with(&preset, &opts, &mut |t: &TickRecord<'_>| {
        found.push(t.output.telemetry.flags.contains(TelemetryFlags::SOURCE_FOUND));
        stale_stops += u32::from(t.output.stale_changed == Some(true));
    })?;
    let radius = preset.converge_radius_m;
    let tick_s = preset.controller.dt_s;
    let found_s = found.iter().position(|&f| f).map(|k| k as f64 * tick_s);
    let found_max_distance_m = r
        .trace
        .rows
        .iter()
        .filter(|row| found.get((row.t / tick_s).round() as usize).copied().unwrap_or(false))
        .map(TraceRow::distance)
        .reduce(f64::max);
    let found_end_max_distance_m = if found.last().copied().unwrap_or(false) {
        let onset = found.iter().rposition(|&f| !f).map_or(0, |k| k + 1);
        let from_s = onset as f64 * tick_s;
        r.trace.rows.iter().filter(|row| row.t >= from_s - 1e-9).map(TraceRow::distance).reduce(f64::max)
    } else {
        None
    };
    let found_first_end_max_distance_m = match (found_s, found.last().copied().unwrap_or(false)) {
        // Found within the last rows' spacing: the last row is where it stands.
        (Some(from_s), true) => r
            .trace
            .rows
            .iter()
            .filter(|row| row.t >= from_s - 1e-9)
            .map(TraceRow::distance)
            .reduce(f64::max)
            .or(Some(r.summary.final_distance_m)),
        _ => None,
    };
    let found_releases = found.windows(2).filter(|w| w[0] && !w[1]).count() as u32;
    let rows = &r.trace.rows;
    let mut angles: Vec<f64> = rows
        .iter()
        .filter(|row| row.distance() >= radius)
        .filter_map(|row| direction_error_deg(row, spec.heading_rad))
        .collect();
    angles.sort_by(f64::total_cmp);
    let mut dir_hist = [0_u32; DIR_BINS];
    for a in &angles {
        let bin = ((a / DIR_BIN_DEG) as usize).min(DIR_BINS - 1);
        dir_hist[bin] += 1;
    }
    let end_t = rows.last().map_or(0.0, |row| row.t);
    let ptp = peak_to_peak(r.trace.since(end_t - crate::metrics::RESIDUAL_WINDOW_S));
    Ok(RunOutcome {
        entry: entry_index,
        spec: *spec,
        settle_s: r.summary.converge_time_s,
        final_distance_m: r.summary.final_distance_m,
        residual_ptp_m: ptp[0].max(ptp[1]),
        peak_demand_ratio: r.summary.peak_demand_ratio,
        dir_err_median_deg: percentile(&angles, 0.5),
        dir_err_p90_deg: percentile(&angles, 0.9),
        found_s,
        found_at_end: found.last().copied().unwrap_or(false),
        found_max_distance_m,
        found_end_max_distance_m,
        found_first_end_max_distance_m,
        found_releases,
        stale_ticks: r.summary.stale_ticks,
        stale_stops,
        dir_hist,
    })
}

/// A set of runs, judged together.
#[derive(Debug, Clone, Serialize)]
pub struct Aggregate {
    /// Runs.
    pub runs: usize,
    /// Runs that settled within the radius and stayed.
    pub settled: usize,
    /// `settled / runs`.
    pub settled_fraction: f64,
    /// Worst settle time; `None` if some run never settled (worse than the horizon).
    pub worst_settle_s: Option<f64>,
    /// Worst settle time among the runs that settled.
    pub worst_of_settled_s: Option<f64>,
    /// Median settle time, a run that never settled counting as infinite; `None` if half
    /// or more never settled.
    pub median_settle_s: Option<f64>,
    /// Median final distance.
    pub median_final_distance_m: f64,
    /// Worst final distance.
    pub worst_final_distance_m: f64,
    /// Median residual peak-to-peak over the last 10 s.
    pub median_residual_ptp_m: f64,
    /// Worst residual peak-to-peak.
    pub worst_residual_ptp_m: f64,
    /// Largest demand over the limits.
    pub peak_demand_ratio: f64,
    /// Runs that report found on their last tick.
    pub found_at_end: usize,
    /// Worst time to the first found report; `None` if some run never reported it.
    pub worst_found_s: Option<f64>,
    /// The farthest any run was from the lamp while reporting found.
    pub found_max_distance_m: Option<f64>,
    /// Settled runs that report found at the end and have stood within [`STILL_RADIUS_M`] of
    /// the lamp since they first reported it.
    pub settled_found_still: usize,
    /// Runs that stopped reporting found after they had, at least once.
    pub runs_with_release: usize,
    /// Runs in which stale or frozen input stopped the robot at least once after it had
    /// started.
    pub runs_with_stale: usize,
    /// Median of the direction error pooled over every row of every run (from the
    /// histogram: the bin's centre).
    pub dir_err_pooled_median_deg: Option<f64>,
    /// 90th percentile of the pooled direction error (bin centre).
    pub dir_err_pooled_p90_deg: Option<f64>,
    /// The pooled histogram: counts per 10 degree bin over 0..180.
    pub dir_err_hist: [u64; DIR_BINS],
}

fn hist_quantile(h: &[u64; DIR_BINS], q: f64) -> Option<f64> {
    let total: u64 = h.iter().sum();
    if total == 0 {
        return None;
    }
    let target = (total as f64 * q).ceil().max(1.0) as u64;
    let mut acc = 0;
    for (i, &c) in h.iter().enumerate() {
        acc += c;
        if acc >= target {
            return Some((i as f64 + 0.5) * DIR_BIN_DEG);
        }
    }
    None
}

impl Aggregate {
    /// The numbers over `runs`.
    pub fn of<'a>(runs: impl IntoIterator<Item = &'a RunOutcome>) -> Aggregate {
        let runs: Vec<&RunOutcome> = runs.into_iter().collect();
        let n = runs.len();
        let mut times: Vec<f64> = runs.iter().map(|r| r.settle_s.unwrap_or(f64::INFINITY)).collect();
        times.sort_by(f64::total_cmp);
        let settled = times.iter().filter(|t| t.is_finite()).count();
        let worst_of_settled_s = times.iter().copied().filter(|t| t.is_finite()).reduce(f64::max);
        let med = median(times.clone());
        let mut hist = [0_u64; DIR_BINS];
        for r in &runs {
            for (h, &c) in hist.iter_mut().zip(&r.dir_hist) {
                *h += u64::from(c);
            }
        }
        Aggregate {
            runs: n,
            settled,
            settled_fraction: if n == 0 { 0.0 } else { settled as f64 / n as f64 },
            worst_settle_s: if settled == n { worst_of_settled_s } else { None },
            worst_of_settled_s,
            median_settle_s: med.is_finite().then_some(med),
            median_final_distance_m: median(runs.iter().map(|r| r.final_distance_m).collect()),
            worst_final_distance_m: runs.iter().map(|r| r.final_distance_m).fold(0.0, f64::max),
            median_residual_ptp_m: median(runs.iter().map(|r| r.residual_ptp_m).collect()),
            worst_residual_ptp_m: runs.iter().map(|r| r.residual_ptp_m).fold(0.0, f64::max),
            peak_demand_ratio: runs.iter().map(|r| r.peak_demand_ratio).fold(0.0, f64::max),
            found_at_end: runs.iter().filter(|r| r.found_at_end).count(),
            worst_found_s: runs
                .iter()
                .map(|r| r.found_s)
                .try_fold(0.0, |acc: f64, t| t.map(|t| acc.max(t)))
                .filter(|_| n > 0),
            found_max_distance_m: runs.iter().filter_map(|r| r.found_max_distance_m).reduce(f64::max),
            settled_found_still: runs
                .iter()
                .filter(|r| {
                    r.settle_s.is_some() && r.found_first_end_max_distance_m.is_some_and(|d| d <= STILL_RADIUS_M)
                })
                .count(),
            runs_with_release: runs.iter().filter(|r| r.found_releases > 0).count(),
            runs_with_stale: runs.iter().filter(|r| r.stale_stops > 0).count(),
            dir_err_pooled_median_deg: hist_quantile(&hist, 0.5),
            dir_err_pooled_p90_deg: hist_quantile(&hist, 0.9),
            dir_err_hist: hist,
        }
    }
}

/// One level of one axis: every run of a design with that level.
#[derive(Debug, Clone, Serialize)]
pub struct Condition {
    /// The axis (`distance_m`, `height_m`, `noise_rel`, `noise_abs_lx`, `lag_s`, `motor`,
    /// `heading`, `seed`), or `target` for the 2 m target condition.
    pub axis: &'static str,
    /// The level, as printed.
    pub level: String,
    /// The numbers.
    pub agg: Aggregate,
}

/// One design's verdict.
#[derive(Debug, Clone, Serialize)]
pub struct DesignResult {
    /// The entry's label.
    pub label: String,
    /// The preset it came from.
    pub preset: String,
    /// The design.
    pub design: Design,
    /// Over every run.
    pub overall: Aggregate,
    /// Per level of each axis, then the target condition.
    pub conditions: Vec<Condition>,
}

/// The whole matrix's result, as written to `matrix.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MatrixResult {
    /// Which path ran the scenarios (`bare-tick`, `full-stack`).
    pub runner: &'static str,
    /// Worker threads it ran on.
    pub threads: usize,
    /// What was run, in words.
    pub plan: String,
    /// The axes.
    pub axes: Axes,
    /// The settle radius (the first entry's preset's).
    pub converge_radius_m: f64,
    /// Per design.
    pub designs: Vec<DesignResult>,
    /// Every run.
    pub runs: Vec<RunOutcome>,
}

fn fmt_level(v: f64) -> String {
    format!("{}", (v * 1000.0).round() / 1000.0)
}

/// Is `spec` the target condition: from 2 m, lamp 0.5 m (5 % ambient), 1 % + 5 lx,
/// 50 ms.
pub fn is_target(s: &RunSpec) -> bool {
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    near(s.distance_m, 2.0)
        && near(s.height_m, 0.5)
        && near(s.ambient_fraction, 0.05)
        && near(s.noise_rel, 0.01)
        && near(s.noise_abs_lx, 5.0)
        && near(s.lag_s, 0.05)
}

/// Picks the runs of one level.
type Pick = Box<dyn Fn(&RunSpec) -> bool>;

/// Is `s` at `k` times the filter's noise assumption `(rel, abs_lx)` in both parts.
fn at_noise_multiple(s: &RunSpec, assumed: (f64, f64), k: f64) -> bool {
    (s.noise_rel - k * assumed.0).abs() < 1e-9 && (s.noise_abs_lx - k * assumed.1).abs() < 1e-9
}

fn conditions(runs: &[&RunOutcome], axes: &Axes, assumed: Option<(f64, f64)>) -> Vec<Condition> {
    let mut out = Vec::new();
    let mut by = |axis: &'static str, levels: Vec<(String, Pick)>| {
        for (level, pick) in levels {
            let sel: Vec<&RunOutcome> = runs.iter().copied().filter(|r| pick(&r.spec)).collect();
            if !sel.is_empty() {
                out.push(Condition { axis, level, agg: Aggregate::of(sel) });
            }
        }
    };
    let f64_levels = |vals: &[f64], get: fn(&RunSpec) -> f64| -> Vec<(String, Pick)> {
        vals.iter().map(|&v| (fmt_level(v), Box::new(move |s: &RunSpec| (get(s) - v).abs() < 1e-9) as Pick)).collect()
    };
    by("distance_m", f64_levels(&axes.distances_m, |s| s.distance_m));
    by("height_m", f64_levels(&axes.heights_m, |s| s.height_m));
    by("ambient", f64_levels(&axes.ambient_fractions, |s| s.ambient_fraction));
    let rels: Vec<f64> = if axes.corners.is_empty() { axes.noise_rel.clone() } else { unique(&axes.corners, 0) };
    let abss: Vec<f64> = if axes.corners.is_empty() { axes.noise_abs_lx.clone() } else { unique(&axes.corners, 1) };
    let lags: Vec<f64> = if axes.corners.is_empty() { axes.lags_s.clone() } else { unique(&axes.corners, 2) };
    by("noise_rel", f64_levels(&rels, |s| s.noise_rel));
    by("noise_abs_lx", f64_levels(&abss, |s| s.noise_abs_lx));
    by("lag_s", f64_levels(&lags, |s| s.lag_s));
    by(
        "motor",
        axes.motors.iter().map(|&m| (m.name().to_owned(), Box::new(move |s: &RunSpec| s.motor == m) as Pick)).collect(),
    );
    by(
        "heading",
        (0..axes.headings_rad.len())
            .map(|i| {
                (
                    format!("{:.0}", axes.headings_rad[i].to_degrees()),
                    Box::new(move |s: &RunSpec| s.heading_index == i) as Pick,
                )
            })
            .collect(),
    );
    by("seed", axes.seeds.iter().map(|&k| (k.to_string(), Box::new(move |s: &RunSpec| s.seed == k) as Pick)).collect());
    if let Some(n) = assumed {
        by(
            "noise_x",
            [1.0, 2.0, 3.0]
                .into_iter()
                .map(|k| (format!("{k}x"), Box::new(move |s: &RunSpec| at_noise_multiple(s, n, k)) as Pick))
                .collect(),
        );
        // The 100-run case: the target condition with twice the assumed noise.
        let twice = move |s: &RunSpec| {
            let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
            near(s.distance_m, 2.0)
                && near(s.height_m, 0.5)
                && near(s.lag_s, 0.05)
                && near(s.ambient_fraction, 0.05)
                && at_noise_multiple(s, n, 2.0)
        };
        by("target_2x", vec![("2m-0.5m-2x-50ms".to_owned(), Box::new(twice) as Pick)]);
    }
    by("target", vec![("2m-0.5m-1%+5lx-50ms".to_owned(), Box::new(is_target) as Pick)]);
    out
}

fn unique(corners: &[[f64; 3]], i: usize) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::new();
    for c in corners {
        if !v.iter().any(|x| (x - c[i]).abs() < 1e-12) {
            v.push(c[i]);
        }
    }
    v
}

/// Why the matrix could not run.
#[derive(Debug, thiserror::Error)]
pub enum MatrixError {
    /// A preset does not fit the matrix (not a TB3 under a lamp) or a scenario broke a rule.
    #[error(transparent)]
    Preset(#[from] PresetError),
    /// The worker pool could not start (`--threads`).
    #[error("threads: cannot start the worker pool: {0}")]
    Pool(String),
}

/// Runs every entry over every scenario with `runner`, in parallel on `threads` workers
/// (default: one per core), and judges them.
pub fn run_matrix(
    runner: &dyn Runner,
    entries: &[Entry],
    axes: &Axes,
    threads: Option<usize>,
) -> Result<MatrixResult, MatrixError> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n.max(1));
    }
    let pool = pool.build().map_err(|e| MatrixError::Pool(e.to_string()))?;
    let specs = axes.specs();
    let jobs: Vec<(usize, &RunSpec)> = (0..entries.len()).flat_map(|e| specs.iter().map(move |s| (e, s))).collect();
    let runs = pool.install(|| {
        jobs.par_iter()
            .map(|&(e, spec)| run_one(runner, e, &entries[e], spec, axes))
            .collect::<Result<Vec<_>, PresetError>>()
    })?;
    let threads = pool.current_num_threads();
    let designs = entries
        .iter()
        .enumerate()
        .map(|(i, entry)| {
            let mine: Vec<&RunOutcome> = runs.iter().filter(|r| r.entry == i).collect();
            DesignResult {
                label: entry.label.clone(),
                preset: entry.preset.name.clone(),
                design: entry.preset.controller.esc.design,
                overall: Aggregate::of(mine.iter().copied()),
                conditions: conditions(
                    &mine,
                    axes,
                    entry.preset.controller.gekf.state_noise.map(|n| (n.noise_rel, n.noise_abs)),
                ),
            }
        })
        .collect();
    Ok(MatrixResult {
        runner: runner.name(),
        threads,
        plan: axes.describe(),
        axes: axes.clone(),
        converge_radius_m: entries.first().map_or(0.1, |e| e.preset.converge_radius_m),
        designs,
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_full_matrix_is_3645_runs_and_both_motor_paths_cover_every_cell() {
        let a = Axes::full();
        let specs = a.specs();
        assert_eq!(specs.len(), 3 * 5 * 3 * 3 * 3 * 3 * 3);
        let opencr = specs.iter().filter(|s| s.motor == MotorKind::Opencr).count();
        assert_eq!(opencr, 1944); // 8 of every 15 heading x seed runs: 3645 x 8 / 15
        // Every (distance, height, noise, floor, lag) cell sees both paths.
        for s in &specs {
            let cell = |o: &&RunSpec| {
                o.distance_m == s.distance_m
                    && o.height_m == s.height_m
                    && o.noise_rel == s.noise_rel
                    && o.noise_abs_lx == s.noise_abs_lx
                    && o.lag_s == s.lag_s
            };
            let paths: Vec<MotorKind> = specs.iter().filter(cell).map(|o| o.motor).collect();
            assert_eq!(paths.len(), 15);
            assert!(paths.contains(&MotorKind::Opencr) && paths.contains(&MotorKind::Xl430));
        }
        assert_eq!(specs.iter().filter(|s| is_target(s)).count(), 15);
        assert_eq!(Axes { motor_rule: MotorRule::Every, ..Axes::full() }.specs().len(), 7290);
        assert_eq!(Axes::quick().specs().len(), 90);
    }

    #[test]
    fn the_extended_matrix_is_9720_runs_with_3x_noise_and_a_bright_room() {
        let a = Axes::extended();
        let specs = a.specs();
        assert_eq!(specs.len(), 3 * 5 * 3 * 3 * 4 * 3 * 3 * 2);
        assert_eq!(specs.len(), 9720);
        let bright = specs.iter().filter(|s| (s.ambient_fraction - 0.20).abs() < 1e-12).count();
        assert_eq!(bright, 4860);
        // tb3 assumes 1 % + 5 lx: 1x, 2x and 3x in both parts, each on every other axis.
        for k in [1.0, 2.0, 3.0] {
            let n = specs.iter().filter(|s| at_noise_multiple(s, (0.01, 5.0), k)).count();
            assert_eq!(n, 3 * 5 * 3 * 3 * 3 * 2, "{k}x");
        }
        // The target condition stays the 15 runs of the issue (5 % ambient only).
        assert_eq!(specs.iter().filter(|s| is_target(s)).count(), 15);
    }

    #[test]
    fn a_spec_sets_start_lamp_noise_lag_and_motor_on_the_base_preset() {
        let base = Preset::load("tb3").unwrap();
        let spec = RunSpec {
            distance_m: 3.0,
            heading_rad: 1.0,
            heading_index: 1,
            height_m: 0.3,
            ambient_fraction: 0.2,
            noise_rel: 0.02,
            noise_abs_lx: 10.0,
            lag_s: 0.15,
            seed: 7,
            motor: MotorKind::Xl430,
        };
        let p = spec.apply(&base, 120.0).unwrap();
        assert!(p.validate().is_ok());
        assert_eq!(p.duration_s, 120.0);
        assert_eq!(p.motor, Some(MotorKind::Xl430));
        let Field::InverseSquare(lamp) = &p.world.field else { panic!("lamp") };
        let Field::InverseSquare(base_lamp) = &base.world.field else { panic!("lamp") };
        assert!((lamp.peak_lx() - base_lamp.peak_lx()).abs() < 1e-9);
        assert!((lamp.ambient - 0.2 * base_lamp.peak_lx()).abs() < 1e-9);
        assert_eq!(lamp.height_m, 0.3);
        let PlantConfig::Tb3 { x_m, y_m, theta_rad, reference, params } = &p.world.plant else { panic!("tb3") };
        assert_eq!((*x_m, *y_m, *theta_rad, *reference), (3.0, 0.0, 1.0, PoseReference::Sensor));
        assert_eq!(params.lag_tau_s, 0.15);
        assert_eq!((p.world.sensor.noise_rel, p.world.sensor.noise_abs, p.world.sensor.seed), (0.02, 10.0, 7));
        // The preset's quantisation and drift stay.
        assert_eq!(p.world.sensor.quantum, base.world.sensor.quantum);
        assert_eq!(p.world.sensor.ambient_drift, base.world.sensor.ambient_drift);
        // Not a TB3 under a lamp: refused, naming the key.
        let seed = Preset::load("seed-sim").unwrap();
        assert!(matches!(spec.apply(&seed, 120.0), Err(PresetError::Invalid { key, .. }) if key == "world.field.kind"));
    }

    #[test]
    fn direction_error_turns_the_estimate_from_odometry_into_the_world_frame() {
        // The robot started facing +y (90 deg): its odometry's +x is the world's +y.
        let row = TraceRow { grad_x: 1.0, grad_y: 0.0, true_grad_x: 0.0, true_grad_y: 2.0, ..TraceRow::default() };
        assert!(direction_error_deg(&row, std::f64::consts::FRAC_PI_2).unwrap() < 1e-9);
        assert!((direction_error_deg(&row, 0.0).unwrap() - 90.0).abs() < 1e-9);
        assert!((direction_error_deg(&row, -std::f64::consts::FRAC_PI_2).unwrap() - 180.0).abs() < 1e-6);
        let flat = TraceRow { grad_x: 1.0, ..TraceRow::default() };
        assert_eq!(direction_error_deg(&flat, 0.0), None);
    }

    #[test]
    fn aggregate_counts_never_settled_as_worse_than_any_time() {
        let spec = Axes::quick().specs()[0];
        let r = |settle_s: Option<f64>| RunOutcome {
            entry: 0,
            spec,
            settle_s,
            final_distance_m: 0.05,
            residual_ptp_m: 0.02,
            peak_demand_ratio: 1.5,
            dir_err_median_deg: None,
            dir_err_p90_deg: None,
            found_s: settle_s,
            found_at_end: settle_s.is_some(),
            found_max_distance_m: settle_s.map(|_| 0.04),
            found_end_max_distance_m: settle_s.map(|_| 0.04),
            found_first_end_max_distance_m: settle_s.map(|_| 0.04),
            found_releases: 0,
            stale_ticks: 0,
            stale_stops: 0,
            dir_hist: [1; DIR_BINS],
        };
        let runs = [r(Some(10.0)), r(Some(30.0)), r(None)];
        let a = Aggregate::of(&runs);
        assert_eq!((a.runs, a.settled), (3, 2));
        assert_eq!(a.worst_settle_s, None);
        assert_eq!(a.worst_of_settled_s, Some(30.0));
        assert_eq!((a.found_at_end, a.worst_found_s, a.found_max_distance_m), (2, None, Some(0.04)));
        assert_eq!(a.settled_found_still, 2);
        assert_eq!(a.median_settle_s, Some(30.0));
        assert_eq!(Aggregate::of(&runs[..2]).worst_settle_s, Some(30.0));
        assert_eq!(Aggregate::of(&[r(None), r(None), r(Some(5.0))]).median_settle_s, None);
        // A flat histogram over 0..180: median 90 (the bin 80..90's centre is 85).
        assert_eq!(a.dir_err_pooled_median_deg, Some(85.0));
    }
}
