//! What a payload field's type must say about itself: its zero, its C type, and (feature
//! `serde`) its JSON form.

/// A type a payload field may have: a fixed-size plain value with a C spelling.
pub trait Field: Copy {
    /// The all-zero value (`zeroed()` is built from these).
    const ZERO: Self;
    /// The C type of the field in docs/bus.md and the layout table (`uint64_t`, `double`, ...).
    const C_TYPE: &'static str;
}

impl Field for u64 {
    const ZERO: Self = 0;
    const C_TYPE: &'static str = "uint64_t";
}

impl Field for u32 {
    const ZERO: Self = 0;
    const C_TYPE: &'static str = "uint32_t";
}

impl Field for i32 {
    const ZERO: Self = 0;
    const C_TYPE: &'static str = "int32_t";
}

impl Field for f64 {
    const ZERO: Self = 0.0;
    const C_TYPE: &'static str = "double";
}

impl Field for [u64; 8] {
    const ZERO: Self = [0; 8];
    const C_TYPE: &'static str = "uint64_t[8]";
}

/// The JSON form of the payload fields (feature `serde`): what the recorder writes and replay
/// reads back. Integers as integers; finite doubles as numbers (shortest round trip); NaN
/// and the infinities, which JSON lacks, as the strings `"NaN"`, `"inf"`, `"-inf"`; flag
/// words as their `u32` (unknown bits kept). Every payload field is `#[serde(with = "wire")]`.
#[cfg(feature = "serde")]
pub mod wire {
    use core::fmt;
    use serde::de::{self, Visitor};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// A field's JSON form.
    pub trait WireJson: Sized {
        /// Writes the field.
        fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error>;
        /// Reads the field back.
        fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error>;
    }

    /// `serde(with)`'s writer.
    pub fn serialize<T: WireJson, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        v.ser(s)
    }

    /// `serde(with)`'s reader.
    pub fn deserialize<'de, T: WireJson, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
        T::de(d)
    }

    macro_rules! plain {
        ($($ty:ty),*) => {$(
            impl WireJson for $ty {
                fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                    self.serialize(s)
                }
                fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                    <$ty>::deserialize(d)
                }
            }
        )*};
    }
    plain!(u64, u32, i32, [u64; 8]);

    impl WireJson for f64 {
        fn ser<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            if self.is_finite() {
                s.serialize_f64(*self)
            } else if self.is_nan() {
                s.serialize_str("NaN")
            } else if *self > 0.0 {
                s.serialize_str("inf")
            } else {
                s.serialize_str("-inf")
            }
        }
        fn de<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            d.deserialize_any(F64Visitor)
        }
    }

    struct F64Visitor;

    impl Visitor<'_> for F64Visitor {
        type Value = f64;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a number or one of \"NaN\", \"inf\", \"-inf\"")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
            match v {
                "NaN" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
            }
        }
    }
}
