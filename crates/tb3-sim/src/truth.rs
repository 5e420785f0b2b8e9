//! Ground truth out: one row per record to the CSV (buffered, flushed every second and at
//! exit) and one `GroundTruth` sample on the bus.
//!
//! [`TruthRow`] is the CSV's one definition: tb3-sim writes it and every reader (the demo's
//! judge, the loopback tests) reads it back with the same serde type, so a column can not be
//! renamed on one side only.

use std::fs::File;
use std::path::{Path, PathBuf};

use lightseek_bus::payload::GroundTruth;
use serde::{Deserialize, Serialize, Serializer};

/// The CSV's columns, in order: [`TruthRow`]'s field names (a test keeps the two equal).
pub const COLUMNS: [&str; 13] = [
    "t",
    "mono_ns",
    "x",
    "y",
    "theta",
    "src_x",
    "src_y",
    "light",
    "cmd_v",
    "cmd_w",
    "wheel_l",
    "wheel_r",
    "motor_zeroed",
];

/// One ground-truth row. The column names are the file format (short, unit-free names the
/// plots and docs use); each field says its unit.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TruthRow {
    /// Simulated time since the simulator started [s], written to the ms.
    #[serde(serialize_with = "decimals_3")]
    pub t: f64,
    /// CLOCK_MONOTONIC when the world was in this state [ns]: the clock the bus stamps use.
    pub mono_ns: u64,
    /// True x of the light sensor, world frame [m].
    #[serde(serialize_with = "decimals_6")]
    pub x: f64,
    /// True y of the light sensor [m].
    #[serde(serialize_with = "decimals_6")]
    pub y: f64,
    /// True heading of the robot, wrapped to [-pi, pi) [rad].
    #[serde(serialize_with = "decimals_6")]
    pub theta: f64,
    /// Light source x [m].
    #[serde(serialize_with = "decimals_6")]
    pub src_x: f64,
    /// Light source y [m].
    #[serde(serialize_with = "decimals_6")]
    pub src_y: f64,
    /// Noise-free light value at the sensor.
    #[serde(serialize_with = "decimals_4")]
    pub light: f64,
    /// Linear velocity the motor device was last commanded, after its clamping [m/s].
    #[serde(serialize_with = "decimals_4")]
    pub cmd_v: f64,
    /// Angular velocity the motor device was last commanded [rad/s].
    #[serde(serialize_with = "decimals_4")]
    pub cmd_w: f64,
    /// Actual left wheel speed, positive forward [rad/s].
    #[serde(serialize_with = "decimals_4")]
    pub wheel_l: f64,
    /// Actual right wheel speed [rad/s].
    #[serde(serialize_with = "decimals_4")]
    pub wheel_r: f64,
    /// 1 while a device watchdog or torque-off holds the wheels at zero, else 0.
    pub motor_zeroed: u32,
}

impl From<&GroundTruth> for TruthRow {
    fn from(r: &GroundTruth) -> Self {
        TruthRow {
            t: r.t_s,
            mono_ns: r.t_ns,
            x: r.x_m,
            y: r.y_m,
            theta: r.theta_rad,
            src_x: r.src_x_m,
            src_y: r.src_y_m,
            light: r.light,
            cmd_v: r.cmd_v_mps,
            cmd_w: r.cmd_w_radps,
            wheel_l: r.wheel_l_radps,
            wheel_r: r.wheel_r_radps,
            motor_zeroed: r.motor_zeroed,
        }
    }
}

impl TruthRow {
    /// Distance from the sensor to the source [m], what a run is judged by.
    pub fn distance(&self) -> f64 {
        (self.x - self.src_x).hypot(self.y - self.src_y)
    }

    /// The motor device was commanded to stand still in this row.
    pub fn is_stopped(&self) -> bool {
        self.cmd_v == 0.0 && self.cmd_w == 0.0
    }
}

// Fixed decimals keep the file as compact and as readable as the format always was (the
// values are far below these resolutions' noise anyway).
fn decimals<S: Serializer>(v: f64, places: usize, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.places$}"))
}

fn decimals_3<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    decimals(*v, 3, s)
}

fn decimals_4<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    decimals(*v, 4, s)
}

fn decimals_6<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    decimals(*v, 6, s)
}

/// Why the CSV failed.
#[derive(Debug, thiserror::Error)]
#[error("truth CSV {path}: {source}")]
pub struct CsvError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong (an I/O error, or a malformed header or row).
    pub source: std::io::Error,
}

/// The truth CSV file.
#[derive(Debug)]
pub struct TruthCsv {
    path: PathBuf,
    out: csv::Writer<File>,
}

impl TruthCsv {
    /// Creates (truncates) `path` and writes the header, so a reader finds a valid (empty)
    /// file from the start.
    pub fn create(path: &Path) -> Result<Self, CsvError> {
        let err = |source| CsvError { path: path.to_owned(), source };
        let file = File::create(path).map_err(err)?;
        let mut out = csv::WriterBuilder::new().has_headers(false).buffer_capacity(64 * 1024).from_writer(file);
        out.write_record(COLUMNS).map_err(|e| err(e.into()))?;
        Ok(Self { path: path.to_owned(), out })
    }

    /// Appends one row (into the buffer).
    pub fn write(&mut self, r: &GroundTruth) -> Result<(), CsvError> {
        self.out.serialize(TruthRow::from(r)).map_err(|e| CsvError { path: self.path.clone(), source: e.into() })
    }

    /// Writes the buffered rows to the file.
    pub fn flush(&mut self) -> Result<(), CsvError> {
        self.out.flush().map_err(|source| CsvError { path: self.path.clone(), source })
    }
}

/// Reads the CSV at `path` (see [`parse`]).
pub fn read(path: &Path) -> Result<Vec<TruthRow>, CsvError> {
    let err = |source| CsvError { path: path.to_owned(), source };
    parse(&std::fs::read_to_string(path).map_err(err)?).map_err(err)
}

/// Parses CSV text, header first. A header that lacks a column is an error naming it; rows
/// that do not parse (the last, half-written line of a file being written) are skipped.
pub fn parse(text: &str) -> std::io::Result<Vec<TruthRow>> {
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    let headers = reader.headers().map_err(std::io::Error::from)?.clone();
    if let Some(missing) = COLUMNS.iter().find(|c| !headers.iter().any(|h| h == **c)) {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("no column `{missing}`")));
    }
    Ok(reader.deserialize::<TruthRow>().filter_map(Result::ok).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> GroundTruth {
        GroundTruth {
            seq: 1,
            t_ns: 123_456_789,
            t_s: 1.25,
            x_m: 0.5,
            y_m: -0.25,
            theta_rad: 3.0,
            src_x_m: 2.0,
            src_y_m: 2.0,
            light: 10.123_456,
            cmd_v_mps: 0.22,
            cmd_w_radps: -1.5,
            wheel_l_radps: 1.0,
            wheel_r_radps: 2.0,
            motor_zeroed: 1,
            _pad: 0,
        }
    }

    fn file(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("tb3-sim-truth-{}-{name}.csv", std::process::id()))
    }

    #[test]
    fn the_header_is_the_row_types_field_names() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(TruthRow::default()).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next(), Some(COLUMNS.join(",").as_str()));
    }

    #[test]
    fn rows_written_read_back_at_the_files_resolution() {
        let path = file("roundtrip");
        let mut csv = TruthCsv::create(&path).unwrap();
        csv.write(&sample()).unwrap();
        csv.flush().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let rows = read(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(
            text,
            "t,mono_ns,x,y,theta,src_x,src_y,light,cmd_v,cmd_w,wheel_l,wheel_r,motor_zeroed\n\
             1.250,123456789,0.500000,-0.250000,3.000000,2.000000,2.000000,10.1235,0.2200,-1.5000,1.0000,2.0000,1\n"
        );
        let want = TruthRow { light: 10.1235, ..TruthRow::from(&sample()) };
        assert_eq!(rows, [want]);
        assert!((rows[0].distance() - 1.5_f64.hypot(2.25)).abs() < 1e-12);
    }

    #[test]
    fn a_half_written_last_row_is_skipped_and_a_missing_column_named() {
        let text = format!("{}\n1.0,5,0,0,0,1,1,2,0,0,0,0,0\n1.01,6,0,0", COLUMNS.join(","));
        let rows = parse(&text).unwrap();
        assert_eq!(rows.len(), 1);
        assert!(rows[0].is_stopped());
        let err = parse("t,mono_ns,x\n1,2,3\n").unwrap_err();
        assert!(err.to_string().contains("no column `y`"), "{err}");
    }
}
