//! The simulator's files (the truth CSV, the timing log) written on a thread of their own, so
//! the world loop never waits on the disk: a write into the page cache can be held for up to
//! 200 ms while other processes fill it (the kernel's dirty-page throttling), whatever the
//! writer's scheduling class, and for that long the 1 kHz world and its emulated devices
//! would stand still.

use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

use lightseek_bus::payload::GroundTruth;
use tracing::warn;

use crate::timing::{TimingLog, TimingLogError};
use crate::truth::{CsvError, TruthCsv};

/// Entries the loop may be ahead of the disk: 30 s at the loop's rates (a truth row, a light
/// line and a wheel command each about 100 per second). Beyond that an entry is dropped and
/// counted, never waited for.
const CAPACITY: usize = 9_000;

/// One thing to write.
enum Entry {
    Truth(GroundTruth),
    Line { device_seq: u32, t_ns: u64 },
    Command { t_ns: u64 },
    Flush,
}

/// Why a file failed: the first error stops the writer, and the loop sees it at its next entry.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FileError {
    /// The truth CSV.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// The timing log.
    #[error(transparent)]
    Timing(#[from] TimingLogError),
    /// The writer thread could not start, or it panicked.
    #[error("the log writer thread: {0}")]
    Thread(String),
}

/// The loop's end of the writer thread.
pub(crate) struct LogWriter {
    tx: Option<SyncSender<Entry>>,
    thread: Option<JoinHandle<Result<(), FileError>>>,
    dropped: u64,
}

impl LogWriter {
    /// Starts the writer for the files that are configured; with neither, no thread runs and
    /// every entry is ignored.
    pub(crate) fn start(csv: Option<TruthCsv>, timing: Option<TimingLog>) -> Result<Self, FileError> {
        if csv.is_none() && timing.is_none() {
            return Ok(Self { tx: None, thread: None, dropped: 0 });
        }
        let (tx, rx) = mpsc::sync_channel(CAPACITY);
        let thread = std::thread::Builder::new()
            .name("tb3-sim-logs".into())
            .spawn(move || write_all(&rx, csv, timing))
            .map_err(|e| FileError::Thread(e.to_string()))?;
        Ok(Self { tx: Some(tx), thread: Some(thread), dropped: 0 })
    }

    /// A truth row.
    pub(crate) fn truth(&mut self, row: &GroundTruth) -> Result<(), FileError> {
        self.send(Entry::Truth(*row))
    }

    /// The light line `device_seq` was written into the light pty at `t_ns`.
    pub(crate) fn line_written(&mut self, device_seq: u32, t_ns: u64) -> Result<(), FileError> {
        self.send(Entry::Line { device_seq, t_ns })
    }

    /// A wheel-command write was read from the motor pty at `t_ns`.
    pub(crate) fn command_received(&mut self, t_ns: u64) -> Result<(), FileError> {
        self.send(Entry::Command { t_ns })
    }

    /// Asks the writer to write out what it holds (it does not wait for it).
    pub(crate) fn flush(&mut self) -> Result<(), FileError> {
        self.send(Entry::Flush)
    }

    /// Entries dropped because the writer was [`CAPACITY`] behind.
    pub(crate) fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Writes everything out and stops the writer; its first error, if any.
    pub(crate) fn finish(&mut self) -> Result<(), FileError> {
        if let Some(tx) = self.tx.take() {
            // Waiting is right here: the loop has stopped, and the files must be whole.
            if tx.send(Entry::Flush).is_err() {
                // The writer already stopped on an error; join() returns it.
            }
        }
        self.join()
    }

    fn send(&mut self, entry: Entry) -> Result<(), FileError> {
        let Some(tx) = self.tx.as_ref() else { return Ok(()) };
        match tx.try_send(entry) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(_)) => {
                if self.dropped == 0 {
                    warn!(capacity = CAPACITY, "the disk is behind the world: log entries dropped (counted at exit)");
                }
                self.dropped += 1;
                Ok(())
            }
            Err(TrySendError::Disconnected(_)) => {
                self.tx = None;
                self.join()
            }
        }
    }

    fn join(&mut self) -> Result<(), FileError> {
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| FileError::Thread("panicked".into()))?,
            None => Ok(()),
        }
    }
}

fn write_all(rx: &Receiver<Entry>, mut csv: Option<TruthCsv>, mut timing: Option<TimingLog>) -> Result<(), FileError> {
    for entry in rx {
        match entry {
            Entry::Truth(row) => {
                if let Some(c) = csv.as_mut() {
                    c.write(&row)?;
                }
            }
            Entry::Line { device_seq, t_ns } => {
                if let Some(t) = timing.as_mut() {
                    t.line_written(device_seq, t_ns)?;
                }
            }
            Entry::Command { t_ns } => {
                if let Some(t) = timing.as_mut() {
                    t.command_received(t_ns)?;
                }
            }
            Entry::Flush => {
                if let Some(c) = csv.as_mut() {
                    c.flush()?;
                }
                if let Some(t) = timing.as_mut() {
                    t.flush()?;
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_reaches_the_files_in_order_and_finish_makes_them_whole() {
        let dir = std::env::temp_dir().join(format!("tb3-sim-log-writer-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (csv_path, timing_path) = (dir.join("truth.csv"), dir.join("timing.csv"));
        let mut w = LogWriter::start(
            Some(TruthCsv::create(&csv_path).unwrap()),
            Some(TimingLog::create(&timing_path).unwrap()),
        )
        .unwrap();
        for k in 1..=500_u64 {
            w.truth(&GroundTruth { t_ns: k * 10_000_000, t_s: k as f64 * 0.01, ..GroundTruth::zeroed() }).unwrap();
            w.line_written(k as u32, k * 10_000_000).unwrap();
            w.command_received(k * 10_000_000 + 1).unwrap();
        }
        w.finish().unwrap();
        assert_eq!(w.dropped(), 0);
        let rows = crate::truth::read(&csv_path).unwrap();
        assert_eq!(rows.len(), 500);
        assert_eq!((rows[0].t, rows[499].t), (0.01, 5.0));
        let timing = crate::timing::parse(&std::fs::read_to_string(&timing_path).unwrap()).unwrap();
        assert_eq!((timing.lines.len(), timing.commands.len()), (500, 500));
        assert_eq!((timing.lines[499], timing.commands[0]), ((500, 5_000_000_000), 10_000_001));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn without_files_nothing_runs_and_entries_are_ignored() {
        let mut w = LogWriter::start(None, None).unwrap();
        w.truth(&GroundTruth::zeroed()).unwrap();
        w.flush().unwrap();
        w.finish().unwrap();
        assert_eq!(w.dropped(), 0);
    }
}
