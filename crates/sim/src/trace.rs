//! The recorded time series of a run and its CSV form.

use std::io::Write;

/// One recorded instant. `x`, `y` are the light sensor's true position (on the TB3, the offset
/// point); `f` is the controller's objective evaluated on the true field.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TraceRow {
    /// Time since the start.
    pub t: f64,
    /// Sensor position, x (true).
    pub x: f64,
    /// Sensor position, y (true).
    pub y: f64,
    /// The objective on the true field at the sensor.
    pub f: f64,
    /// Dither amplitude, x.
    pub a_x: f64,
    /// Dither amplitude, y.
    pub a_y: f64,
    /// Source position, x.
    pub src_x: f64,
    /// Source position, y.
    pub src_y: f64,
    /// True heading (TB3; 0 for the point).
    pub theta: f64,
    /// True light value at the sensor.
    pub light: f64,
    /// The objective the controller measured (0 while stopped).
    pub f_meas: f64,
    /// Gradient estimate, x.
    pub grad_x: f64,
    /// Gradient estimate, y.
    pub grad_y: f64,
    /// True gradient of the objective, x.
    pub true_grad_x: f64,
    /// True gradient of the objective, y.
    pub true_grad_y: f64,
    /// Amplitude target, x.
    pub j_x: f64,
    /// Amplitude target, y.
    pub j_y: f64,
    /// Planar demand, x (0 while stopped).
    pub ux: f64,
    /// Planar demand, y.
    pub uy: f64,
    /// Commanded forward speed (TB3).
    pub v: f64,
    /// Commanded turn rate (TB3).
    pub omega: f64,
    /// Commanded left wheel speed (TB3, before the motor path).
    pub wheel_l: f64,
    /// Commanded right wheel speed.
    pub wheel_r: f64,
}

/// CSV header, in the order of [`TraceRow::values`].
pub const COLUMNS: [&str; 23] = [
    "t",
    "x",
    "y",
    "f",
    "a_x",
    "a_y",
    "src_x",
    "src_y",
    "theta",
    "light",
    "f_meas",
    "grad_x",
    "grad_y",
    "true_grad_x",
    "true_grad_y",
    "j_x",
    "j_y",
    "ux",
    "uy",
    "v",
    "omega",
    "wheel_l",
    "wheel_r",
];

impl TraceRow {
    /// The values in [`COLUMNS`] order.
    pub fn values(&self) -> [f64; 23] {
        [
            self.t,
            self.x,
            self.y,
            self.f,
            self.a_x,
            self.a_y,
            self.src_x,
            self.src_y,
            self.theta,
            self.light,
            self.f_meas,
            self.grad_x,
            self.grad_y,
            self.true_grad_x,
            self.true_grad_y,
            self.j_x,
            self.j_y,
            self.ux,
            self.uy,
            self.v,
            self.omega,
            self.wheel_l,
            self.wheel_r,
        ]
    }

    /// Distance of the sensor from the source.
    pub fn distance(&self) -> f64 {
        (self.x - self.src_x).hypot(self.y - self.src_y)
    }
}

/// All rows of a run, in time order.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// The rows, oldest first.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// An empty trace with room for `n` rows, so a run does not reallocate.
    pub fn with_capacity(n: usize) -> Self {
        Trace { rows: Vec::with_capacity(n) }
    }

    /// Appends a row (rows must come in time order).
    pub fn push(&mut self, row: TraceRow) {
        self.rows.push(row);
    }

    /// Rows at or after `t_s`.
    pub fn since(&self, t_s: f64) -> &[TraceRow] {
        let i = self.rows.partition_point(|r| r.t < t_s);
        &self.rows[i..]
    }

    /// Writes the CSV (header, then one line per row).
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        writeln!(w, "{}", COLUMNS.join(","))?;
        for r in &self.rows {
            let mut first = true;
            for v in r.values() {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{v}")?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }
}
