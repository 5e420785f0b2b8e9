//! Sequence-number continuity: gaps, duplicates and restarts, with `u32` wraparound.
//!
//! Both counters wrap, so every comparison is a wrapping difference: a step of less than
//! 2^31 counts as forward and anything else as backward. `4294967295 -> 0` is therefore a
//! normal step of one, and device time rolling over after 49.7 days is not a restart.

/// Wrapping differences at or above this are steps backwards.
const BACKWARDS_FROM: u32 = 1 << 31;

/// What one sequence-bearing line (sample or device error) means for continuity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeqVerdict {
    /// First line seen since construction or [`SequenceTracker::clear`]: nothing to compare.
    First,
    /// Exactly the expected number.
    InOrder,
    /// Forward jump: `missed` slots between `expected_seq` and `got_seq` never arrived.
    Gap {
        /// The number that should have come.
        expected_seq: u32,
        /// The number that came.
        got_seq: u32,
        /// How many numbers were skipped (`got_seq - expected_seq`, wrapping).
        missed: u32,
    },
    /// The sequence number or the device clock went backwards without a banner: the board
    /// restarted (or the stream is otherwise discontinuous); tracking restarts from here.
    Restart,
    /// Same number as the previous line; the line is not new and must be dropped.
    Duplicate,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    /// Nothing known: the next number is taken as it comes.
    Unknown,
    /// A banner was seen: the device promises to start at 0.
    AfterBanner,
    /// Last accepted line.
    Tracking { last_seq: u32, last_ms: u32 },
}

/// Tracks the last accepted `(seq, device_ms)` and classifies each new pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SequenceTracker {
    state: State,
}

impl Default for SequenceTracker {
    fn default() -> Self {
        Self::new()
    }
}

impl SequenceTracker {
    /// A tracker that has seen nothing yet.
    pub fn new() -> Self {
        Self { state: State::Unknown }
    }

    /// Classifies `(seq, device_ms)` and, unless it is a duplicate, makes it the new last.
    pub fn observe(&mut self, seq: u32, device_ms: u32) -> SeqVerdict {
        let verdict = match self.state {
            State::Unknown => SeqVerdict::First,
            State::AfterBanner => gap_or_in_order(0, seq),
            State::Tracking { last_seq, last_ms } => {
                let seq_step = seq.wrapping_sub(last_seq);
                let ms_step = device_ms.wrapping_sub(last_ms);
                if seq_step >= BACKWARDS_FROM || ms_step >= BACKWARDS_FROM {
                    SeqVerdict::Restart
                } else if seq_step == 0 {
                    SeqVerdict::Duplicate
                } else {
                    gap_or_in_order(last_seq.wrapping_add(1), seq)
                }
            }
        };
        if verdict != SeqVerdict::Duplicate {
            self.state = State::Tracking { last_seq: seq, last_ms: device_ms };
        }
        verdict
    }

    /// Records a boot banner; the next number is expected to be 0. Returns whether a
    /// stream was being tracked, i.e. whether the banner interrupts one.
    pub fn on_banner(&mut self) -> bool {
        let was_tracking = matches!(self.state, State::Tracking { .. });
        self.state = State::AfterBanner;
        was_tracking
    }

    /// Forgets everything, e.g. after the serial port was reopened.
    pub fn clear(&mut self) {
        self.state = State::Unknown;
    }

    /// The number the next line should carry, when known.
    pub fn expected_seq(&self) -> Option<u32> {
        match self.state {
            State::Unknown => None,
            State::AfterBanner => Some(0),
            State::Tracking { last_seq, .. } => Some(last_seq.wrapping_add(1)),
        }
    }
}

fn gap_or_in_order(expected_seq: u32, got_seq: u32) -> SeqVerdict {
    let missed = got_seq.wrapping_sub(expected_seq);
    if missed == 0 { SeqVerdict::InOrder } else { SeqVerdict::Gap { expected_seq, got_seq, missed } }
}
