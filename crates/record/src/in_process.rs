//! The recorder on a thread of the calling process (the demo, tests): started, waited for
//! until it serves, stopped and joined.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::process::{Started, ValidRecordConfig, record};
use crate::recorder::Counts;

/// Why an in-process recorder did not start or did not finish cleanly.
#[derive(Debug, thiserror::Error)]
pub enum InProcessError {
    /// The thread could not be created.
    #[error("starting the recorder thread: {0}")]
    Spawn(std::io::Error),
    /// The recorder stopped with an error.
    #[error("{0}")]
    Recorder(String),
    /// It was not serving within the time given.
    #[error("it did not start within {0:?}")]
    NotStarted(Duration),
    /// The recorder's thread panicked.
    #[error("the recorder thread panicked")]
    Panicked,
}

/// A recorder running on its own thread (named `recorder`).
#[derive(Debug)]
pub struct InProcess {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<Result<Counts, String>>,
    /// Where it records and serves.
    pub started: Started,
}

impl InProcess {
    /// Starts [`record`] with `cfg` and waits up to `timeout` until it serves.
    ///
    /// # Errors
    /// The thread could not start, or the recorder failed or was not serving in time (it is
    /// then stopped).
    pub fn start(cfg: ValidRecordConfig, timeout: Duration) -> Result<Self, InProcessError> {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = std::sync::mpsc::channel();
        let thread = {
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name("recorder".into())
                .spawn(move || {
                    let mut started = |s: Started| {
                        // A caller that gave up waiting is fine.
                        tx.send(s).ok();
                    };
                    record(&cfg, &|| stop.load(Ordering::Relaxed), &mut || {}, &mut started).map_err(|e| e.to_string())
                })
                .map_err(InProcessError::Spawn)?
        };
        match rx.recv_timeout(timeout) {
            Ok(started) => Ok(InProcess { stop, thread, started }),
            Err(_) => {
                stop.store(true, Ordering::Relaxed);
                Err(match thread.join() {
                    Ok(Err(e)) => InProcessError::Recorder(e),
                    Ok(Ok(_)) => InProcessError::NotStarted(timeout),
                    Err(_) => InProcessError::Panicked,
                })
            }
        }
    }

    /// Stops the recorder (closing its file) and returns what it counted.
    ///
    /// # Errors
    /// The recorder had stopped with an error, or its thread panicked.
    pub fn finish(self) -> Result<Counts, InProcessError> {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.join().map_err(|_| InProcessError::Panicked)?.map_err(InProcessError::Recorder)
    }
}
