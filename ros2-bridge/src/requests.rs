//! Service calls (start, pause, resume) waiting for the daemon's answer. A call becomes a
//! `ModeRequest` with an id of this bridge's own; the daemon echoes the id in the next
//! `ModeState` it publishes, with what it did. A call the daemon does not answer within the
//! timeout (not running, or paused by SIGSTOP) is answered `success = false` saying so.
//! At most [`MAX_PENDING`] calls wait at once: a flood of calls is refused at once, not queued.

use lightseek_bus::payload::{ModeAction, ModeState, OperatingMode, RequestResult};
use lightseek_ros2::msg::std_srvs::TriggerResponse;

/// Calls waiting at most at once.
pub const MAX_PENDING: usize = 8;

/// One waiting call; `Id` is the DDS request id to answer.
#[derive(Debug, Clone)]
struct Pending<Id> {
    id: Id,
    request_id: u64,
    action: ModeAction,
    deadline_ns: u64,
}

/// Counters of the service path.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RequestCounters {
    /// Calls sent to the daemon.
    pub sent: u64,
    /// Calls the daemon answered.
    pub answered: u64,
    /// Calls not answered in time.
    pub timed_out: u64,
    /// Calls refused because too many were waiting.
    pub refused_busy: u64,
}

/// The calls in flight.
#[derive(Debug)]
pub struct Requests<Id> {
    next_id: u64,
    timeout_ns: u64,
    pending: Vec<Pending<Id>>,
    counters: RequestCounters,
}

/// What to do with a new call.
#[derive(Debug, PartialEq)]
pub enum Submitted {
    /// Send this request id to the daemon.
    Send(u64),
    /// Answer at once with this (too many waiting).
    Refuse(TriggerResponse),
}

impl<Id> Requests<Id> {
    /// Ids start at `id_base` (the process id in the upper half, so two requesters never
    /// share an id) and count up.
    pub fn new(id_base: u64, timeout_ns: u64) -> Self {
        Requests { next_id: id_base.max(1), timeout_ns, pending: Vec::new(), counters: RequestCounters::default() }
    }

    /// The counters.
    pub fn counters(&self) -> RequestCounters {
        self.counters
    }

    /// Registers a call for `action`.
    pub fn submit(&mut self, id: Id, action: ModeAction, now_ns: u64) -> Submitted {
        if self.pending.len() >= MAX_PENDING {
            self.counters.refused_busy += 1;
            return Submitted::Refuse(TriggerResponse {
                success: false,
                message: format!("{MAX_PENDING} calls already wait for lightseekd"),
            });
        }
        let request_id = self.next_id;
        self.next_id += 1;
        self.pending.push(Pending { id, request_id, action, deadline_ns: now_ns.saturating_add(self.timeout_ns) });
        self.counters.sent += 1;
        Submitted::Send(request_id)
    }

    /// The answer to a waiting call, if `m` is the daemon's record of it.
    pub fn on_mode(&mut self, m: &ModeState) -> Option<(Id, TriggerResponse)> {
        let i = self.pending.iter().position(|p| p.request_id == m.request_id)?;
        let p = self.pending.swap_remove(i);
        self.counters.answered += 1;
        let mode = OperatingMode::name_of(m.mode);
        let result = RequestResult::from_code(m.request_result);
        let success = matches!(result, Some(RequestResult::Accepted | RequestResult::Unchanged));
        let message = format!("{}: {} (mode {mode})", p.action.name(), RequestResult::name_of(m.request_result));
        Some((p.id, TriggerResponse { success, message }))
    }

    /// When the first waiting call times out; `None` with none waiting (the loop then need
    /// not wake for the daemon's mode records).
    pub fn next_deadline_ns(&self) -> Option<u64> {
        self.pending.iter().map(|p| p.deadline_ns).min()
    }

    /// The calls whose time ran out, answered `success = false`.
    pub fn expire(&mut self, now_ns: u64) -> Vec<(Id, TriggerResponse)> {
        let mut out = Vec::new();
        let mut i = 0;
        while i < self.pending.len() {
            if now_ns >= self.pending[i].deadline_ns {
                let p = self.pending.swap_remove(i);
                self.counters.timed_out += 1;
                out.push((
                    p.id,
                    TriggerResponse {
                        success: false,
                        message: format!(
                            "{}: lightseekd did not answer within {} ms",
                            p.action.name(),
                            self.timeout_ns / 1_000_000
                        ),
                    },
                ));
            } else {
                i += 1;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn state(request_id: u64, mode: OperatingMode, result: RequestResult) -> ModeState {
        let mut m = ModeState::zeroed();
        m.request_id = request_id;
        m.mode = mode.code();
        m.request_result = result.code();
        m
    }

    #[test]
    fn the_daemons_answer_goes_to_its_call() {
        let mut r = Requests::<&str>::new(7 << 32, 1000 * MS);
        let Submitted::Send(a) = r.submit("a", ModeAction::Start, 0) else { panic!() };
        let Submitted::Send(b) = r.submit("b", ModeAction::Pause, 0) else { panic!() };
        assert_eq!((a, b), ((7 << 32), (7 << 32) + 1));
        // Another requester's record is not ours.
        assert_eq!(r.on_mode(&state(5, OperatingMode::Seeking, RequestResult::Accepted)), None);
        let (id, resp) = r.on_mode(&state(b, OperatingMode::Paused, RequestResult::Accepted)).unwrap();
        assert_eq!(id, "b");
        assert!(resp.success);
        assert_eq!(resp.message, "pause: accepted (mode paused)");
        let (id, resp) = r.on_mode(&state(a, OperatingMode::Paused, RequestResult::Refused)).unwrap();
        assert_eq!((id, resp.success), ("a", false));
        assert_eq!(r.counters().answered, 2);
    }

    #[test]
    fn an_unanswered_call_fails_after_the_timeout() {
        let mut r = Requests::<u32>::new(1, 1000 * MS);
        assert!(matches!(r.submit(1, ModeAction::Resume, 0), Submitted::Send(1)));
        assert_eq!(r.next_deadline_ns(), Some(1000 * MS));
        assert!(r.expire(999 * MS).is_empty());
        let out = r.expire(1000 * MS);
        assert_eq!(r.next_deadline_ns(), None);
        assert_eq!(out.len(), 1);
        assert!(!out[0].1.success);
        assert_eq!(out[0].1.message, "resume: lightseekd did not answer within 1000 ms");
        assert_eq!(r.counters().timed_out, 1);
    }

    #[test]
    fn a_flood_of_calls_is_refused_not_queued() {
        let mut r = Requests::<usize>::new(1, 1000 * MS);
        for i in 0..MAX_PENDING {
            assert!(matches!(r.submit(i, ModeAction::Start, 0), Submitted::Send(_)));
        }
        assert!(matches!(
            r.submit(99, ModeAction::Start, 0),
            Submitted::Refuse(TriggerResponse { success: false, .. })
        ));
        assert_eq!(r.counters().refused_busy, 1);
    }
}
