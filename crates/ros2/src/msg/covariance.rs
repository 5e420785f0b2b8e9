//! `float64[36]`, the 6x6 row-major covariance of `PoseWithCovariance` and
//! `TwistWithCovariance` (x, y, z, rotation about x, y, z). serde's arrays stop at 32, so the
//! fixed array is written as a 36-tuple: CDR puts no length before a fixed array.

use core::fmt;

use serde::de::{Error, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A 6x6 covariance, row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance6(pub [f64; 36]);

impl Default for Covariance6 {
    fn default() -> Self {
        Covariance6([0.0; 36])
    }
}

impl Covariance6 {
    /// A diagonal covariance (variances of x, y, z, roll, pitch, yaw).
    pub fn diagonal(variances: [f64; 6]) -> Self {
        let mut c = [0.0; 36];
        for (i, v) in variances.iter().enumerate() {
            c[i * 7] = *v;
        }
        Covariance6(c)
    }
}

impl Serialize for Covariance6 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for v in &self.0 {
            t.serialize_element(v)?;
        }
        t.end()
    }
}

struct CovVisitor;

impl<'de> Visitor<'de> for CovVisitor {
    type Value = Covariance6;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("36 float64 values")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance6, A::Error> {
        let mut c = [0.0; 36];
        for (i, slot) in c.iter_mut().enumerate() {
            *slot = seq.next_element()?.ok_or_else(|| A::Error::invalid_length(i, &self))?;
        }
        Ok(Covariance6(c))
    }
}

impl<'de> Deserialize<'de> for Covariance6 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_tuple(36, CovVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagonal_puts_each_variance_on_the_diagonal() {
        let c = Covariance6::diagonal([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!((c.0[0], c.0[7], c.0[14], c.0[21], c.0[28], c.0[35]), (1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
        assert_eq!(c.0.iter().filter(|v| **v != 0.0).count(), 6);
    }
}
