//! Parser events to bus samples: which events become a [`LightSample`] and which flags it
//! carries.

use lightseek_bus::{LightFlags, LightSample};
use lightseek_lux::{Event, Record};

/// Remembers what happened since the last published sample (reset, gap, reconnect) and
/// stamps it onto the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleStream {
    pending: LightFlags,
}

impl Default for SampleStream {
    fn default() -> Self {
        Self::new()
    }
}

impl SampleStream {
    /// The first sample ever is a first sample after a reset: there is nothing before it
    /// to difference against.
    pub fn new() -> Self {
        Self { pending: LightFlags::FIRST_AFTER_RESET }
    }

    /// The port was (re)opened: continuity with earlier samples is unknown.
    pub fn on_connect(&mut self) {
        self.pending.insert(LightFlags::FIRST_AFTER_RESET);
    }

    /// Flags the next sample will carry.
    pub fn pending(&self) -> LightFlags {
        self.pending
    }

    /// Maps one parser event. Returns the sample to publish (`seq` 0: the publisher sets
    /// it) for a sample line, `None` otherwise.
    ///
    /// A device error line (`LUXERR`) takes a sequence slot without a value, so the next
    /// published sample gets `AFTER_GAP`: its `device_seq` skips a value. A banner sets
    /// `FIRST_AFTER_RESET` even when the parser reports no reset (banner before any sample).
    pub fn on_event(&mut self, event: &Event<'_>, t_read_ns: u64) -> Option<LightSample> {
        match *event {
            Event::Line(Record::Sample { seq, device_ms, value }) => {
                if !value.is_finite() {
                    // The parser never delivers these; never publish one regardless.
                    return None;
                }
                let flags = self.pending;
                self.pending = LightFlags::NONE;
                Some(LightSample {
                    seq: 0,
                    t_read_ns,
                    device_seq: seq,
                    device_ms,
                    value,
                    flags,
                    _pad: 0,
                    t_publish_ns: 0,
                })
            }
            Event::Line(Record::DeviceError { .. }) | Event::Gap { .. } => {
                self.pending.insert(LightFlags::AFTER_GAP);
                None
            }
            Event::Line(Record::Boot { .. }) | Event::Reset { .. } => {
                self.pending.insert(LightFlags::FIRST_AFTER_RESET);
                None
            }
            Event::Rejected(_) => None,
        }
    }
}
