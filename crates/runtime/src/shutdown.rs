//! Clean shutdown on SIGINT and SIGTERM.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Set once a stop was requested; cheap to poll from a loop.
#[derive(Debug, Clone)]
pub struct Shutdown {
    flag: Arc<AtomicBool>,
}

/// The signal handler could not be installed.
#[derive(Debug, thiserror::Error)]
#[error("cannot install the SIGINT/SIGTERM handler: {0}")]
pub struct ShutdownError(#[from] ctrlc::Error);

/// The process's one handler flag, so a second `install` (tests running several process
/// skeletons in one binary) returns it instead of failing.
static INSTALLED: Mutex<Option<Shutdown>> = Mutex::new(None);

impl Shutdown {
    /// Installs the SIGINT/SIGTERM handler; later calls return the same flag.
    pub fn install() -> Result<Self, ShutdownError> {
        let mut installed = INSTALLED.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(s) = installed.as_ref() {
            return Ok(s.clone());
        }
        let s = Shutdown::manual();
        let flag = s.flag.clone();
        ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))?;
        *installed = Some(s.clone());
        Ok(s)
    }

    /// A flag with no signal handler, for tests and embedding.
    pub fn manual() -> Self {
        Shutdown { flag: Arc::new(AtomicBool::new(false)) }
    }

    /// True once a signal arrived or [`request`](Self::request) was called: loops end their
    /// current step and return.
    pub fn requested(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }

    /// Asks every holder of this flag to stop, as a signal would.
    pub fn request(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }
}
