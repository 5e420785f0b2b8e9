//! Exit codes that say what happened, for systemd and scripts, and the one trait that maps a
//! process's typed error onto them.

use std::process::ExitCode;

/// Why a process ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Clean shutdown on request (SIGINT/SIGTERM).
    Ok = 0,
    /// Bad configuration or command line: fix the input; restarting will not help.
    Config = 2,
    /// A device (serial port) is missing, busy or failed.
    Device = 3,
    /// The iceoryx2 bus could not be opened (another instance, or wrong user).
    Bus = 4,
    /// A runtime fault the process could not recover from.
    Fault = 5,
}

impl Exit {
    /// The numeric code, as the shell and systemd see it.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// For a `run` that logs its own failures and returns an `Exit`: `Ok` stays `Ok`, any
    /// other code becomes an error the skeleton does not log a second time.
    pub fn into_result(self) -> Result<(), Reported> {
        match self {
            Exit::Ok => Ok(()),
            other => Err(Reported(other)),
        }
    }
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> Self {
        ExitCode::from(e.code())
    }
}

/// How a process's error ends the process. Implemented by each process's run error, so the
/// exit code is decided next to the error's variants and nowhere else.
pub trait ExitReason {
    /// The exit code this error ends the process with.
    fn exit(&self) -> Exit;

    /// True when the error was already logged where it happened; the skeleton then does not
    /// log it again (each error is reported once).
    fn reported(&self) -> bool {
        false
    }
}

/// An error its process already logged; only its exit code is left to report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("ended with exit code {}", .0.code())]
pub struct Reported(pub Exit);

impl ExitReason for Reported {
    fn exit(&self) -> Exit {
        self.0
    }

    fn reported(&self) -> bool {
        true
    }
}
