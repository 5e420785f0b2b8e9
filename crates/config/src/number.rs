//! Numbers with a rule, checked as they are read (a file's bad value is named by its dotted
//! path) or parsed from a flag.

use serde::{Deserialize, Serialize};

use crate::InvalidValue;

/// Checks `value > 0` and finite: [`Positive`]'s rule, for a value checked at validation (the
/// error shows the value once, beside its key).
pub fn positive(key: &str, value: f64) -> Result<f64, InvalidValue> {
    Positive::try_from(value).map(Positive::get).map_err(|_| InvalidValue::new(key, value, Positive::RULE))
}

/// A finite number > 0, checked as it is read (`#[serde(try_from = "f64")]`) or parsed (a
/// flag: `FromStr`).
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct Positive(f64);

/// A finite number >= 0 (0 often meaning off), checked as [`Positive`] is.
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct NonNegative(f64);

macro_rules! checked_f64 {
    ($ty:ident, $ok:expr, $rule:literal) => {
        impl $ty {
            /// The rule's words.
            pub const RULE: &'static str = $rule;

            /// The number.
            pub fn get(self) -> f64 {
                self.0
            }
        }

        impl TryFrom<f64> for $ty {
            type Error = String;
            fn try_from(v: f64) -> Result<Self, String> {
                let ok: fn(f64) -> bool = $ok;
                if ok(v) { Ok($ty(v)) } else { Err(format!("{v}: {}", $ty::RULE)) }
            }
        }

        impl From<$ty> for f64 {
            fn from(v: $ty) -> f64 {
                v.0
            }
        }

        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                let v: f64 = s.trim().parse().map_err(|e| format!("{s:?}: {e}"))?;
                $ty::try_from(v)
            }
        }
    };
}

checked_f64!(Positive, |v| v.is_finite() && v > 0.0, "must be finite and > 0");
checked_f64!(NonNegative, |v| v.is_finite() && v >= 0.0, "must be finite and >= 0");
