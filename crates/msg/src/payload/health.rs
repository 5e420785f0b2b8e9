//! `Health`: a periodic liveness and status record, one service per process.

use crate::decl::*;

/// A process whose health has been silent this long has failed (hung or gone): the bound
/// `lightseek status` reports a failure by and the lab's demo stops on, so the two agree.
/// Processes publish health once a second by default.
pub const HEALTH_SILENCE_NS: u64 = 2_000_000_000;

/// Which process a [`Health`] record describes (the `process` field).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProcessKind {
    /// The light sensor driver.
    SensorDriver = 1,
    /// The control daemon (lightseekd).
    Daemon = 2,
    /// The motor bridge.
    MotorBridge = 3,
    /// The simulated world and fake devices.
    Sim = 4,
}

impl ProcessKind {
    /// Every process kind, in code order.
    pub const ALL: [ProcessKind; 4] =
        [ProcessKind::SensorDriver, ProcessKind::Daemon, ProcessKind::MotorBridge, ProcessKind::Sim];

    /// The raw code stored on the bus.
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// Decodes a raw code; `None` for 0 (unset) and unknown codes.
    pub const fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Self::SensorDriver),
            2 => Some(Self::Daemon),
            3 => Some(Self::MotorBridge),
            4 => Some(Self::Sim),
            _ => None,
        }
    }

    /// The name used in the health service name (`<prefix>/health/<name>`).
    pub const fn service_segment(self) -> &'static str {
        match self {
            Self::SensorDriver => "sensor_driver",
            Self::Daemon => "daemon",
            Self::MotorBridge => "motor_bridge",
            Self::Sim => "sim",
        }
    }
}

/// Lifecycle state of a process (the `state` field).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HealthState {
    /// Initialising: devices opening, ports connecting.
    Starting = 1,
    /// Working normally.
    Running = 2,
    /// Working but impaired (device lost, stale input, errors); `fault` says why.
    Degraded = 3,
    /// Shutting down cleanly (last record before exit).
    Stopping = 4,
}

impl HealthState {
    /// The raw code stored on the bus.
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// Decodes a raw code; `None` for 0 (unset) and unknown codes.
    pub const fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Self::Starting),
            2 => Some(Self::Running),
            3 => Some(Self::Degraded),
            4 => Some(Self::Stopping),
            _ => None,
        }
    }
}

/// Fault codes for the `fault` field; 0 means no fault. Codes are shared by all processes.
pub mod fault {
    /// No fault.
    pub const NONE: u32 = 0;
    /// The device (serial port) is missing or was unplugged.
    pub const DEVICE_DISCONNECTED: u32 = 1;
    /// The device sends data that fails to parse or check (garbage, checksum, CRC).
    pub const DEVICE_PROTOCOL: u32 = 2;
    /// The device stopped answering in time.
    pub const DEVICE_TIMEOUT: u32 = 3;
    /// The process' input on the bus is stale or missing.
    pub const INPUT_STALE: u32 = 4;
    /// A numeric failure (NaN, divergence) forced a reset.
    pub const NUMERIC: u32 = 5;
    /// The real-time loop overran its deadline.
    pub const OVERRUN: u32 = 6;
    /// A bus (iceoryx2) operation failed.
    pub const BUS: u32 = 7;

    /// Human-readable name of a fault code (`"unknown"` for codes this version lacks).
    pub const fn name(code: u32) -> &'static str {
        match code {
            NONE => "none",
            DEVICE_DISCONNECTED => "device_disconnected",
            DEVICE_PROTOCOL => "device_protocol",
            DEVICE_TIMEOUT => "device_timeout",
            INPUT_STALE => "input_stale",
            NUMERIC => "numeric",
            OVERRUN => "overrun",
            BUS => "bus",
            _ => "unknown",
        }
    }
}

/// Defines one process' counter slots: a `usize` constant per slot and `NAMES` in slot order.
macro_rules! counter_slots {
    ($(#[$meta:meta])* $module:ident { $( $(#[$cmeta:meta])* $name:ident = $slot:literal; )* }) => {
        $(#[$meta])*
        pub mod $module {
            $( $(#[$cmeta])* pub const $name: usize = $slot; )*
            /// Slot names in slot order (upper case, as the constants), for status tools.
            pub const NAMES: [&str; super::super::HEALTH_COUNTERS] = [$( stringify!($name) ),*];
            const _: () = {
                let mut i = 0;
                $( assert!($slot == i, "counter slots must be 0, 1, 2, ... in order"); i += 1; )*
                assert!(i == super::super::HEALTH_COUNTERS);
            };
        }
    };
}

/// Slot assignment of `Health::counters`, per process. All counters are totals since the
/// process started (monotonically increasing) unless the name says otherwise.
pub mod counters {
    counter_slots! {
        /// `process = SensorDriver`.
        sensor_driver {
            /// Light samples published.
            SAMPLES_PUBLISHED = 0;
            /// Lines rejected for a bad checksum.
            BAD_CHECKSUM = 1;
            /// Lines rejected as garbage or partial.
            BAD_LINE = 2;
            /// Samples rejected for a NaN/infinite value.
            BAD_VALUE = 3;
            /// Sequence gaps detected (samples published with `AFTER_GAP`).
            GAPS = 4;
            /// Device resets detected.
            DEVICE_RESETS = 5;
            /// Serial port (re)opens after a disconnect.
            RECONNECTS = 6;
            /// Serial read errors.
            READ_ERRORS = 7;
        }
    }

    counter_slots! {
        /// `process = Daemon`.
        daemon {
            /// Control ticks run.
            TICKS = 0;
            /// Ticks that started after their deadline.
            OVERRUNS = 1;
            /// GEKF measurement updates (new samples used).
            GEKF_UPDATES = 2;
            /// Ticks with stale or missing light input (zero command sent).
            STALE_TICKS = 3;
            /// Filter resets.
            FILTER_RESETS = 4;
            /// Wheel commands published.
            COMMANDS_PUBLISHED = 5;
            /// Light samples received.
            SAMPLES_RECEIVED = 6;
            /// Largest single tick cost so far, in ns (a maximum, not a count).
            MAX_TICK_COST_NS = 7;
        }
    }

    counter_slots! {
        /// `process = MotorBridge`.
        motor_bridge {
            /// Wheel commands written to the device.
            COMMANDS_APPLIED = 0;
            /// Times the command watchdog zeroed the wheels.
            WATCHDOG_ZEROINGS = 1;
            /// Serial I/O errors.
            SERIAL_ERRORS = 2;
            /// Status packets with a bad CRC.
            CRC_ERRORS = 3;
            /// Device transactions that timed out.
            TIMEOUTS = 4;
            /// Wheel states published.
            STATES_PUBLISHED = 5;
            /// Serial port (re)opens after a disconnect.
            RECONNECTS = 6;
            /// Commands rejected (non-finite or otherwise invalid).
            COMMANDS_REJECTED = 7;
        }
    }

    counter_slots! {
        /// `process = Sim`.
        sim {
            /// World integration steps.
            WORLD_STEPS = 0;
            /// Lines sent by the fake light sensor.
            SENSOR_LINES_SENT = 1;
            /// Dynamixel packets answered by the fake motor device.
            DXL_PACKETS = 2;
            /// Dynamixel packets received with a bad CRC.
            DXL_CRC_ERRORS = 3;
            /// Times the fake device's heartbeat watchdog zeroed the wheels.
            HEARTBEAT_TIMEOUTS = 4;
            /// Faults injected on purpose.
            FAULTS_INJECTED = 5;
            /// Reserved, 0.
            RESERVED_6 = 6;
            /// Reserved, 0.
            RESERVED_7 = 7;
        }
    }

    use super::ProcessKind;

    /// Slot names of `process`' counters.
    pub const fn names(process: ProcessKind) -> &'static [&'static str; super::HEALTH_COUNTERS] {
        match process {
            ProcessKind::SensorDriver => &sensor_driver::NAMES,
            ProcessKind::Daemon => &daemon::NAMES,
            ProcessKind::MotorBridge => &motor_bridge::NAMES,
            ProcessKind::Sim => &sim::NAMES,
        }
    }
}

/// Number of counter slots in a [`Health`] record.
pub const HEALTH_COUNTERS: usize = 8;

payload! {
    /// Liveness and status of one process, published periodically (and on every state change).
    pub struct Health as "lightseek::Health", 96 bytes, derive(PartialEq, Eq) {
        /// Publisher sequence number, +1 per record, starting at 1.
        pub seq: u64 ["-"],
        /// CLOCK_MONOTONIC when the record was published.
        pub t_ns: u64 ["ns"],
        /// [`ProcessKind`] code.
        pub process: u32 ["code"],
        /// [`HealthState`] code.
        pub state: u32 ["code"],
        /// A [`fault`] code; 0 = none.
        pub fault: u32 ["code"],
        /// Explicit padding to the 8-byte alignment; always 0.
        pub _pad: u32 ["-"],
        /// Process-specific counters, slots defined in [`counters`].
        pub counters: [u64; HEALTH_COUNTERS] ["-"],
    }
}

impl Health {
    /// A zeroed record for `process` in `state`.
    pub const fn new(process: ProcessKind, state: HealthState) -> Self {
        let mut h = Self::zeroed();
        h.process = process.code();
        h.state = state.code();
        h
    }

    /// Decoded `process`; `None` if unset or unknown.
    pub const fn process_kind(&self) -> Option<ProcessKind> {
        ProcessKind::from_code(self.process)
    }

    /// Decoded `state`; `None` if unset or unknown.
    pub const fn health_state(&self) -> Option<HealthState> {
        HealthState::from_code(self.state)
    }
}
