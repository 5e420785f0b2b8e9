//! Light fields: the objective the robot climbs, evaluated at a time and a floor point.
//!
//! Every field has an analytic gradient so tests and the simulator can compare the GEKF's
//! estimate against the truth. The source may move ([`SourcePath`]) to exercise re-adaptation.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::validate::{InvalidValue, finite, non_negative, out_of_range, positive};

/// One waypoint of a moving source: at `t_s` the source is at (`x_m`, `y_m`).
///
/// In TOML a waypoint is the array `[t_s, x_m, y_m]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "[f64; 3]", into = "[f64; 3]")]
pub struct Waypoint {
    /// When the source is here.
    pub t_s: f64,
    /// Source position, x.
    pub x_m: f64,
    /// Source position, y.
    pub y_m: f64,
}

impl From<[f64; 3]> for Waypoint {
    fn from([t_s, x_m, y_m]: [f64; 3]) -> Self {
        Waypoint { t_s, x_m, y_m }
    }
}

impl From<Waypoint> for [f64; 3] {
    fn from(w: Waypoint) -> Self {
        [w.t_s, w.x_m, w.y_m]
    }
}

/// How the source gets from one waypoint to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WaypointMode {
    /// The source teleports at each waypoint time (a lamp switched elsewhere).
    Jump,
    /// The source moves at constant velocity between consecutive waypoints.
    Linear,
}

/// Where the light source is over time.
///
/// Before the first waypoint the source sits at the first; after the last it stays there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SourcePath {
    /// A source that never moves.
    Fixed {
        /// Source position, x.
        x_m: f64,
        /// Source position, y.
        y_m: f64,
    },
    /// A source following waypoints with strictly increasing times.
    Waypoints {
        /// Jump or move linearly between points.
        mode: WaypointMode,
        /// `[t_s, x_m, y_m]` entries, times strictly increasing.
        points: Vec<Waypoint>,
    },
}

impl SourcePath {
    /// A fixed source at (`x_m`, `y_m`).
    pub fn fixed(x_m: f64, y_m: f64) -> Self {
        SourcePath::Fixed { x_m, y_m }
    }

    /// Checks finiteness, a non-empty waypoint list and strictly increasing times.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        match self {
            SourcePath::Fixed { x_m, y_m } => {
                finite("x_m", *x_m)?;
                finite("y_m", *y_m)?;
            }
            SourcePath::Waypoints { points, .. } => {
                if points.is_empty() {
                    return Err(InvalidValue::new("points", "[]", "must have at least one entry"));
                }
                let mut previous_t_s = f64::NEG_INFINITY;
                for (i, w) in points.iter().enumerate() {
                    finite(&format!("points[{i}].t_s"), w.t_s)?;
                    finite(&format!("points[{i}].x_m"), w.x_m)?;
                    finite(&format!("points[{i}].y_m"), w.y_m)?;
                    if w.t_s <= previous_t_s {
                        return Err(InvalidValue::new(
                            &format!("points[{i}].t_s"),
                            w.t_s,
                            "must be later than the previous entry's",
                        ));
                    }
                    previous_t_s = w.t_s;
                }
            }
        }
        Ok(())
    }

    /// Source position at `t_s`. An empty waypoint list (rejected by `validate`) yields the
    /// origin rather than a panic.
    pub fn position(&self, t_s: f64) -> Vector2<f64> {
        match self {
            SourcePath::Fixed { x_m, y_m } => Vector2::new(*x_m, *y_m),
            SourcePath::Waypoints { mode, points } => {
                // Number of waypoints already reached; binary search keeps long paths cheap.
                let reached = points.partition_point(|w| w.t_s <= t_s);
                let (Some(first), Some(last)) = (points.first(), points.last()) else {
                    return Vector2::zeros();
                };
                if reached == 0 {
                    return Vector2::new(first.x_m, first.y_m);
                }
                let (Some(a), next) = (points.get(reached - 1), points.get(reached)) else {
                    return Vector2::new(last.x_m, last.y_m);
                };
                match (mode, next) {
                    (WaypointMode::Linear, Some(b)) => {
                        let s = (t_s - a.t_s) / (b.t_s - a.t_s);
                        Vector2::new(a.x_m + s * (b.x_m - a.x_m), a.y_m + s * (b.y_m - a.y_m))
                    }
                    _ => Vector2::new(a.x_m, a.y_m),
                }
            }
        }
    }
}

/// The seed's concave quadratic: `f = peak - kx/2 (x - sx)^2 - ky/2 (y - sy)^2`.
///
/// The seed's phase-1 field `10 - (x-1)^2/2 - 3(y-1)^2/2` is `peak = 10, kx = 1, ky = 3`
/// with the source at (1, 1). Units are the field's own (unitless in the seed); `kx`, `ky`
/// are curvatures in value per m².
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadraticField {
    /// Value at the source.
    pub peak: f64,
    /// Curvature along x (value per m²), positive so the source is the maximum.
    pub kx: f64,
    /// Curvature along y (value per m²), positive so the source is the maximum.
    pub ky: f64,
    /// Where the peak is over time.
    pub source: SourcePath,
}

impl QuadraticField {
    /// The seed's phase-1 field, source fixed at (1, 1).
    pub fn seed_phase1() -> Self {
        QuadraticField { peak: 10.0, kx: 1.0, ky: 3.0, source: SourcePath::fixed(1.0, 1.0) }
    }

    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        finite("peak", self.peak)?;
        positive("kx", self.kx)?;
        positive("ky", self.ky)?;
        self.source.validate().map_err(|e| e.within("source"))
    }

    /// Value at offset `d = p - s` from the source.
    fn value_at_offset(&self, d: Vector2<f64>) -> f64 {
        self.peak - 0.5 * (self.kx * d.x * d.x + self.ky * d.y * d.y)
    }

    fn gradient_at_offset(&self, d: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(-self.kx * d.x, -self.ky * d.y)
    }
}

/// A point lamp `height_m` above the floor point `s`, seen by an upward-facing sensor on
/// the floor, with isotropic falloff: `I = power / (|p - s|^2 + h^2) + ambient`.
///
/// Units: `power` in lx·m² (numerically the lamp's luminous intensity in cd), `ambient` and
/// the value in lx. The incidence-angle cosine is deliberately left out: the model is the
/// plain inverse-square law the brief names, smooth everywhere and maximal at `s`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InverseSquareField {
    /// Lamp strength in lx·m².
    pub power: f64,
    /// Lamp height above the floor in m; positive, so the field is finite at the source.
    pub height_m: f64,
    /// Uniform background illuminance in lx.
    pub ambient: f64,
    /// Where the lamp is over time.
    pub source: SourcePath,
}

impl InverseSquareField {
    /// Builds the field from what one measures: `peak_lx` directly under the lamp and the
    /// ambient level as a fraction of that peak (e.g. 1000 lx, 0.05, 0.5 m gives
    /// ambient 50 lx and power 237.5 lx·m²).
    pub fn from_peak(
        peak_lx: f64,
        ambient_fraction: f64,
        height_m: f64,
        source: SourcePath,
    ) -> Result<Self, InvalidValue> {
        positive("peak_lx", peak_lx)?;
        finite("ambient_fraction", ambient_fraction)?;
        if !(0.0..1.0).contains(&ambient_fraction) {
            return Err(out_of_range("ambient_fraction", ambient_fraction, "[0, 1)"));
        }
        positive("height_m", height_m)?;
        let ambient = peak_lx * ambient_fraction;
        let field = InverseSquareField { power: (peak_lx - ambient) * height_m * height_m, height_m, ambient, source };
        field.validate()?;
        Ok(field)
    }

    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        positive("power", self.power)?;
        positive("height_m", self.height_m)?;
        non_negative("ambient", self.ambient)?;
        self.source.validate().map_err(|e| e.within("source"))
    }

    /// Value directly under the lamp: `power / h^2 + ambient`.
    pub fn peak_lx(&self) -> f64 {
        self.power / (self.height_m * self.height_m) + self.ambient
    }

    fn value_at_offset(&self, d: Vector2<f64>) -> f64 {
        self.power / (d.norm_squared() + self.height_m * self.height_m) + self.ambient
    }

    fn gradient_at_offset(&self, d: Vector2<f64>) -> Vector2<f64> {
        let q = d.norm_squared() + self.height_m * self.height_m;
        d * (-2.0 * self.power / (q * q))
    }
}

/// A light field over the floor plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Field {
    /// The seed's quadratic objective.
    Quadratic(QuadraticField),
    /// A lamp above the floor: inverse-square plus ambient.
    InverseSquare(InverseSquareField),
}

impl Field {
    /// Checks the field's values, keys relative to the field.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        match self {
            Field::Quadratic(q) => q.validate(),
            Field::InverseSquare(i) => i.validate(),
        }
    }

    /// Where the source is at `t_s`.
    pub fn source(&self, t_s: f64) -> Vector2<f64> {
        self.source_path().position(t_s)
    }

    /// The source's trajectory.
    pub fn source_path(&self) -> &SourcePath {
        match self {
            Field::Quadratic(q) => &q.source,
            Field::InverseSquare(i) => &i.source,
        }
    }

    /// Field value at time `t_s` and floor point `p`.
    pub fn value(&self, t_s: f64, p: Vector2<f64>) -> f64 {
        let d = p - self.source(t_s);
        match self {
            Field::Quadratic(q) => q.value_at_offset(d),
            Field::InverseSquare(i) => i.value_at_offset(d),
        }
    }

    /// Analytic spatial gradient at time `t_s` and point `p` (value per m).
    pub fn gradient(&self, t_s: f64, p: Vector2<f64>) -> Vector2<f64> {
        let d = p - self.source(t_s);
        match self {
            Field::Quadratic(q) => q.gradient_at_offset(d),
            Field::InverseSquare(i) => i.gradient_at_offset(d),
        }
    }
}

impl From<QuadraticField> for Field {
    fn from(q: QuadraticField) -> Self {
        Field::Quadratic(q)
    }
}

impl From<InverseSquareField> for Field {
    fn from(i: InverseSquareField) -> Self {
        Field::InverseSquare(i)
    }
}
