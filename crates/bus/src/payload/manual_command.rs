//! `ManualCommand`: a velocity command from a teleop source (docs/operating.md).

use iceoryx2::prelude::ZeroCopySend;

use crate::layout::{FieldLayout, PayloadLayout};

/// The deadman: the daemon commands zero and pauses when the source holding manual has sent
/// no valid command for this long.
pub const MANUAL_DEADMAN_NS: u64 = 500_000_000;

/// A teleop velocity for the base, on `<prefix>/manual_cmd`. The daemon takes over from the
/// controller on the first valid one (mode manual; not after a pause until the teleop side
/// was silent for [`MANUAL_DEADMAN_NS`]; one sender, by its publisher id, at a time), passes it through the same drive limits
/// and safety chain as the controller's commands (non-finite: refused; outside the limits:
/// clamped; both counted in [`ModeState`](crate::payload::ModeState)), and commands zero
/// and pauses when `ModeState`'s source sends nothing for [`MANUAL_DEADMAN_NS`] (0.5 s), so a
/// source repeats its command (10-20 Hz) for as long as it wants the robot to move.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("lightseek::ManualCommand")]
pub struct ManualCommand {
    /// Publisher sequence number, +1 per command, starting at 1 (per publisher).
    pub seq: u64,
    /// CLOCK_MONOTONIC when the source issued the command; one older than the deadman time
    /// when it arrives is refused.
    pub t_ns: u64,
    /// Forward speed of the base.
    pub linear_mps: f64,
    /// Yaw rate of the base, counter-clockwise positive.
    pub angular_radps: f64,
    /// [`CommandSource`](crate::payload::CommandSource) code of the sender.
    pub source: u32,
    /// Explicit padding to the 8-byte alignment; always 0.
    pub _pad: u32,
}

const _: () = assert!(core::mem::size_of::<ManualCommand>() == 40);
const _: () = assert!(core::mem::align_of::<ManualCommand>() == 8);
const _: () = assert!(ManualCommand::LAYOUT.is_dense());
const _: () = assert!(ManualCommand::LAYOUT.size == core::mem::size_of::<ManualCommand>());

impl ManualCommand {
    /// The iceoryx2 type name (must equal the `#[type_name]` attribute).
    pub const TYPE_NAME: &'static str = "lightseek::ManualCommand";

    /// Byte layout contract, mirrored by docs/bus.md.
    pub const LAYOUT: PayloadLayout = PayloadLayout {
        type_name: Self::TYPE_NAME,
        size: 40,
        align: 8,
        fields: &[
            FieldLayout::new("seq", 0, 8, "uint64_t", "-"),
            FieldLayout::new("t_ns", 8, 8, "uint64_t", "ns"),
            FieldLayout::new("linear_mps", 16, 8, "double", "m/s"),
            FieldLayout::new("angular_radps", 24, 8, "double", "rad/s"),
            FieldLayout::new("source", 32, 4, "uint32_t", "code"),
            FieldLayout::new("_pad", 36, 4, "uint32_t", "-"),
        ],
    };

    /// All fields zero: a zero velocity from no source.
    pub const fn zeroed() -> Self {
        Self { seq: 0, t_ns: 0, linear_mps: 0.0, angular_radps: 0.0, source: 0, _pad: 0 }
    }

    /// `linear_mps`, `angular_radps` from `source`, stamped `t_ns`.
    pub const fn new(source: crate::payload::CommandSource, linear_mps: f64, angular_radps: f64, t_ns: u64) -> Self {
        Self { seq: 0, t_ns, linear_mps, angular_radps, source: source.code(), _pad: 0 }
    }
}

impl Default for ManualCommand {
    fn default() -> Self {
        Self::zeroed()
    }
}
