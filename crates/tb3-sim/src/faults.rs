//! Fault injection: the `--faults` SPEC (`T:kind:DUR,...`, seconds since start) and the
//! schedule the world loop asks "what is active now?".

use core::fmt;
use core::str::FromStr;

/// What to break.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FaultKind {
    /// Random bytes instead of light lines.
    Garbage,
    /// No light lines (sequence numbers still advance, so the reader sees a gap).
    Drop,
    /// The same light value repeated, sequence advancing.
    Freeze,
    /// Light lines with value `nan` and a correct checksum.
    Nan,
    /// Close the light pty, then recreate it and re-point the symlink.
    Disconnect,
    /// A boot banner, then sequence and device clock restart at 0 (instantaneous).
    Reset,
    /// Corrupt the CRC of the motor device's replies.
    MotorCrc,
    /// The motor device does not reply.
    MotorSilent,
    /// The motor device replies with a wrong id.
    MotorWrongId,
    /// The motor device replies with a "result fail" error byte and no data.
    MotorStatusError,
}

impl FaultKind {
    /// Every kind, with its SPEC name.
    pub const ALL: [(FaultKind, &'static str); 10] = [
        (FaultKind::Garbage, "garbage"),
        (FaultKind::Drop, "drop"),
        (FaultKind::Freeze, "freeze"),
        (FaultKind::Nan, "nan"),
        (FaultKind::Disconnect, "disconnect"),
        (FaultKind::Reset, "reset"),
        (FaultKind::MotorCrc, "motor-crc"),
        (FaultKind::MotorSilent, "motor-silent"),
        (FaultKind::MotorWrongId, "motor-wrong-id"),
        (FaultKind::MotorStatusError, "motor-status-error"),
    ];

    /// The SPEC name.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(k, _)| *k == self).map_or("?", |(_, n)| n)
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FaultKind {
    type Err = ();
    fn from_str(s: &str) -> Result<Self, ()> {
        Self::ALL.iter().find(|(_, n)| *n == s).map(|(k, _)| *k).ok_or(())
    }
}

/// One scheduled fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// What breaks.
    pub kind: FaultKind,
    /// Start, seconds since the simulator started.
    pub start_s: f64,
    /// How long it lasts; 0 for `reset` is fine (it is instantaneous).
    pub duration_s: f64,
}

impl Fault {
    /// True while the fault is in force at `t_s` (`[start, start + duration)`).
    pub fn active_at(&self, t_s: f64) -> bool {
        t_s >= self.start_s && t_s < self.start_s + self.duration_s
    }
}

/// Why a SPEC was rejected; each names the offending item.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaultSpecError {
    /// Not three `:`-separated parts.
    #[error("item {index} `{item}`: expected T:kind:DUR (seconds), e.g. 5:garbage:1")]
    Shape {
        /// 1-based item number.
        index: usize,
        /// The item's text.
        item: String,
    },
    /// The start is not a finite number >= 0.
    #[error("item {index} `{item}`: start `{value}` is not a finite number >= 0")]
    Start {
        /// 1-based item number.
        index: usize,
        /// The item's text.
        item: String,
        /// The start as written.
        value: String,
    },
    /// The duration is not a finite number >= 0.
    #[error("item {index} `{item}`: duration `{value}` is not a finite number >= 0")]
    Duration {
        /// 1-based item number.
        index: usize,
        /// The item's text.
        item: String,
        /// The duration as written.
        value: String,
    },
    /// A zero duration for a fault that lasts (all but `reset`).
    #[error("item {index} `{item}`: duration must be > 0 for `{kind}`")]
    ZeroDuration {
        /// 1-based item number.
        index: usize,
        /// The item's text.
        item: String,
        /// The fault kind.
        kind: FaultKind,
    },
    /// No such fault kind.
    #[error("item {index} `{item}`: unknown fault kind `{kind}` (known: {known})", known = known_kinds())]
    Kind {
        /// 1-based item number.
        index: usize,
        /// The item's text.
        item: String,
        /// The kind as written.
        kind: String,
    },
}

fn known_kinds() -> String {
    FaultKind::ALL.iter().map(|(_, n)| *n).collect::<Vec<_>>().join(", ")
}

/// Every fault of a run, in start order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultPlan {
    faults: Vec<Fault>,
}

fn non_negative(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0)
}

impl FaultPlan {
    /// Parses `T:kind:DUR[,T:kind:DUR...]`; an empty SPEC means no faults.
    pub fn parse(spec: &str) -> Result<Self, FaultSpecError> {
        let mut faults = Vec::new();
        for (i, item) in spec.split(',').map(str::trim).enumerate().filter(|(_, s)| !s.is_empty()) {
            let index = i + 1;
            let owned = || item.to_owned();
            let parts: Vec<&str> = item.split(':').collect();
            let [t, kind, dur] = parts.as_slice() else {
                return Err(FaultSpecError::Shape { index, item: owned() });
            };
            let start_s = non_negative(t).ok_or_else(|| FaultSpecError::Start {
                index,
                item: owned(),
                value: (*t).to_owned(),
            })?;
            let kind: FaultKind = kind.trim().parse().map_err(|()| FaultSpecError::Kind {
                index,
                item: owned(),
                kind: kind.trim().to_owned(),
            })?;
            let duration_s = non_negative(dur).ok_or_else(|| FaultSpecError::Duration {
                index,
                item: owned(),
                value: (*dur).to_owned(),
            })?;
            if duration_s == 0.0 && kind != FaultKind::Reset {
                return Err(FaultSpecError::ZeroDuration { index, item: owned(), kind });
            }
            faults.push(Fault { kind, start_s, duration_s });
        }
        faults.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        Ok(Self { faults })
    }

    /// The faults, in start order.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// True if a fault of `kind` is in force at `t_s`.
    pub fn active(&self, kind: FaultKind, t_s: f64) -> bool {
        self.faults.iter().any(|f| f.kind == kind && f.active_at(t_s))
    }
}

/// Walks a plan forward in time, reporting each fault once when it starts.
#[derive(Debug, Clone)]
pub struct FaultClock {
    plan: FaultPlan,
    next: usize,
}

impl FaultClock {
    /// A clock before the plan's first fault.
    pub fn new(plan: FaultPlan) -> Self {
        Self { plan, next: 0 }
    }

    /// The whole plan, for "what is active now?".
    pub fn plan(&self) -> &FaultPlan {
        &self.plan
    }

    /// The next fault whose start is at or before `t_s` and was not yet reported.
    pub fn starting(&mut self, t_s: f64) -> Option<Fault> {
        let fault = *self.plan.faults.get(self.next)?;
        if fault.start_s <= t_s {
            self.next += 1;
            Some(fault)
        } else {
            None
        }
    }
}
