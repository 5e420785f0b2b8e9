//! Which motor path drives the wheels: the one enum the bridge, the emulators, the simulator
//! and the CLI all use.

use core::fmt;
use core::str::FromStr;

use serde::{Deserialize, Serialize};

/// The motor path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotorKind {
    /// The OpenCR board (Dynamixel id 200, TurtleBot3 firmware): twist commands, 0.01 m/s
    /// and 0.01 rad/s resolution.
    #[default]
    Opencr,
    /// The two XL430-W250-T wheels directly (U2D2): wheel speeds in 0.229 rpm units.
    Xl430,
}

impl MotorKind {
    /// Every kind, in the order the docs list them.
    pub const ALL: [MotorKind; 2] = [MotorKind::Opencr, MotorKind::Xl430];

    /// The name used in TOML files and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            MotorKind::Opencr => "opencr",
            MotorKind::Xl430 => "xl430",
        }
    }
}

impl fmt::Display for MotorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A motor kind name that is not `opencr` or `xl430`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownMotorKind;

impl fmt::Display for UnknownMotorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown motor kind (expected opencr or xl430)")
    }
}

impl core::error::Error for UnknownMotorKind {}

impl FromStr for MotorKind {
    type Err = UnknownMotorKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        MotorKind::ALL.into_iter().find(|k| k.name() == s).ok_or(UnknownMotorKind)
    }
}
