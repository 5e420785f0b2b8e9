//! The device ends of the sensor-to-wheel path, for `lightseek bench`: when each `$LUX` line
//! went into the light pty, and when each wheel-command write came out of the motor pty.
//! One CSV, buffered, flushed every second and at exit.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The CSV header, in column order.
pub const HEADER: &str = "event,t_ns,device_seq";

/// Why the timing log failed.
#[derive(Debug, thiserror::Error)]
#[error("timing log {path}: {source}")]
pub struct TimingLogError {
    /// The log file.
    pub path: PathBuf,
    /// What the system said.
    pub source: std::io::Error,
}

/// The timing log file.
#[derive(Debug)]
pub struct TimingLog {
    path: PathBuf,
    out: BufWriter<File>,
}

impl TimingLog {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self, TimingLogError> {
        let err = |source| TimingLogError { path: path.to_owned(), source };
        let file = File::create(path).map_err(err)?;
        let mut out = BufWriter::with_capacity(64 * 1024, file);
        writeln!(out, "{HEADER}").map_err(err)?;
        Ok(Self { path: path.to_owned(), out })
    }

    /// The line with `device_seq` was fully written into the light pty at `t_ns`.
    pub fn line_written(&mut self, device_seq: u32, t_ns: u64) -> Result<(), TimingLogError> {
        writeln!(self.out, "lux,{t_ns},{device_seq}").map_err(|source| self.error(source))
    }

    /// A write of the wheel command was read from the motor pty at `t_ns`.
    pub fn command_received(&mut self, t_ns: u64) -> Result<(), TimingLogError> {
        writeln!(self.out, "cmd,{t_ns},").map_err(|source| self.error(source))
    }

    /// Writes what is buffered to the file.
    ///
    /// # Errors
    /// The write failed.
    pub fn flush(&mut self) -> Result<(), TimingLogError> {
        self.out.flush().map_err(|source| self.error(source))
    }

    fn error(&self, source: std::io::Error) -> TimingLogError {
        TimingLogError { path: self.path.clone(), source }
    }
}

/// A timing log read back.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Timing {
    /// `(device_seq, t_ns)` of each line written, in order.
    pub lines: Vec<(u32, u64)>,
    /// `t_ns` of each wheel-command write received, in order.
    pub commands: Vec<u64>,
}

/// Why a timing log could not be read back.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TimingParseError {
    /// The first line is not [`HEADER`].
    #[error("the header is not `{HEADER}`")]
    Header,
    /// A row does not parse.
    #[error("line {line}: {what}")]
    Row {
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        what: String,
    },
}

/// Parses a timing log; a last line cut short (the writer was killed) is ignored.
pub fn parse(text: &str) -> Result<Timing, TimingParseError> {
    let mut rows = text.lines();
    if rows.next() != Some(HEADER) {
        return Err(TimingParseError::Header);
    }
    let complete = if text.ends_with('\n') { usize::MAX } else { text.lines().count() - 1 };
    let mut timing = Timing::default();
    for (i, row) in rows.enumerate() {
        let line = i + 2;
        if line > complete {
            break;
        }
        let bad = |what: &str| TimingParseError::Row { line, what: what.to_owned() };
        let mut cols = row.split(',');
        let (Some(event), Some(t), Some(seq), None) = (cols.next(), cols.next(), cols.next(), cols.next()) else {
            return Err(bad("expected 3 columns"));
        };
        let t_ns: u64 = t.parse().map_err(|_| bad("t_ns is not an integer"))?;
        match event {
            "lux" => timing.lines.push((seq.parse().map_err(|_| bad("device_seq is not an integer"))?, t_ns)),
            "cmd" => timing.commands.push(t_ns),
            _ => return Err(bad("event must be lux or cmd")),
        }
    }
    Ok(timing)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_written_reads_back() -> Result<(), Box<dyn std::error::Error>> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("timing.csv");
        let mut log = TimingLog::create(&path)?;
        log.line_written(7, 1_000)?;
        log.command_received(1_500)?;
        log.line_written(8, 21_000)?;
        log.flush()?;
        let t = parse(&std::fs::read_to_string(&path)?)?;
        assert_eq!(t, Timing { lines: vec![(7, 1_000), (8, 21_000)], commands: vec![1_500] });
        Ok(())
    }

    #[test]
    fn a_cut_last_line_is_ignored_and_bad_rows_are_named() {
        assert_eq!(
            parse("event,t_ns,device_seq\nlux,5,1\ncmd,6"),
            Ok(Timing { lines: vec![(1, 5)], commands: vec![] })
        );
        assert_eq!(parse("t,x\n"), Err(TimingParseError::Header));
        assert_eq!(
            parse("event,t_ns,device_seq\nlux,x,1\n"),
            Err(TimingParseError::Row { line: 2, what: "t_ns is not an integer".into() })
        );
        assert_eq!(
            parse("event,t_ns,device_seq\nfoo,1,1\n"),
            Err(TimingParseError::Row { line: 2, what: "event must be lux or cmd".into() })
        );
    }
}
