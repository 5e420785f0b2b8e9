//! sd_notify READY / WATCHDOG / STOPPING when run by systemd; nothing otherwise.

use std::cell::Cell;

use tracing::debug;

use crate::clock::monotonic_ns;

/// Keeps the systemd watchdog fed at half its interval, and remembers what it announced so
/// the process skeleton can send STOPPING once after READY.
#[derive(Debug)]
pub struct Systemd {
    active: bool,
    watchdog_period_ns: Option<u64>,
    next_ping_ns: u64,
    ready_sent: Cell<bool>,
    stopping_sent: Cell<bool>,
}

impl Systemd {
    /// Reads `NOTIFY_SOCKET` and `WATCHDOG_USEC` from the environment.
    pub fn from_env() -> Self {
        let active = std::env::var_os("NOTIFY_SOCKET").is_some();
        let watchdog_period_ns = if active {
            sd_notify::watchdog_enabled().map(|d| u64::try_from(d.as_nanos() / 2).unwrap_or(u64::MAX))
        } else {
            None
        };
        Systemd {
            active,
            watchdog_period_ns,
            next_ping_ns: 0,
            ready_sent: Cell::new(false),
            stopping_sent: Cell::new(false),
        }
    }

    fn send(&self, state: &[sd_notify::NotifyState<'_>]) {
        if self.active
            && let Err(e) = sd_notify::notify(state)
        {
            debug!("sd_notify failed: {e}");
        }
    }

    /// The process is up and serving: `Type=notify` units count as started from here.
    pub fn ready(&self) {
        self.ready_sent.set(true);
        self.send(&[sd_notify::NotifyState::Ready]);
    }

    /// True once [`ready`](Self::ready) was called.
    pub fn is_ready(&self) -> bool {
        self.ready_sent.get()
    }

    /// Call from the main loop only while the process is healthy; pings when due.
    pub fn keep_alive(&mut self) {
        let Some(period) = self.watchdog_period_ns else { return };
        let now = monotonic_ns();
        if now >= self.next_ping_ns {
            self.send(&[sd_notify::NotifyState::Watchdog]);
            self.next_ping_ns = now + period;
        }
    }

    /// The process has begun its shutdown, so systemd does not mistake the wind-down for a
    /// hang. Sent once: later calls do nothing.
    pub fn stopping(&self) {
        if !self.stopping_sent.replace(true) {
            self.send(&[sd_notify::NotifyState::Stopping]);
        }
    }
}
