//! Sensors that disagree: each robot's light sensor reads `gain * true + offset`, a
//! calibration error a cooperative estimator must allow for when it uses a neighbour's
//! reading (issue 26, item 4). Applied by handing the robot's world the field as its sensor
//! sees it, which both field kinds represent exactly, so the sensor model is unchanged.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::field::{Field, InverseSquareField, QuadraticField};

/// Mixed with the fleet's seed and a robot's id (its own stream, apart from the odometry
/// error's, so adding a calibration error does not change the drawn odometry errors).
const STREAM_SALT: u64 = 0x3C6E_F372_FE94_F82B;

/// One robot's sensor calibration error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorCalibration {
    /// Reading over truth (1.05: the sensor reads 5 % high).
    pub gain: f64,
    /// Added to every reading, in the field's unit (lx for a lamp).
    pub offset_lx: f64,
}

impl Default for SensorCalibration {
    fn default() -> Self {
        Self::NONE
    }
}

impl SensorCalibration {
    /// A sensor that reads the truth.
    pub const NONE: SensorCalibration = SensorCalibration { gain: 1.0, offset_lx: 0.0 };

    /// Robot `robot_id`'s calibration drawn from `seed`: gain `1 +- gain_error` and offset
    /// `+- offset_lx`, exactly those magnitudes with random signs.
    pub fn draw(gain_error: f64, offset_lx: f64, seed: u64, robot_id: u16) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ STREAM_SALT ^ u64::from(robot_id).wrapping_mul(0x9E37_79B9));
        let mut sign = || if rng.random::<bool>() { 1.0 } else { -1.0 };
        SensorCalibration { gain: 1.0 + sign() * gain_error, offset_lx: sign() * offset_lx }
    }

    /// The field as this sensor sees it: `gain * value + offset` everywhere, the source where
    /// it is. A lamp's power and ambient scale and the offset adds to the ambient; a
    /// quadratic's curvatures scale and the offset adds to its peak.
    pub fn seen_field(&self, field: &Field) -> Field {
        match field {
            Field::InverseSquare(f) => Field::InverseSquare(InverseSquareField {
                power: f.power * self.gain,
                ambient: f.ambient * self.gain + self.offset_lx,
                ..f.clone()
            }),
            Field::Quadratic(f) => Field::Quadratic(QuadraticField {
                peak: f.peak * self.gain + self.offset_lx,
                kx: f.kx * self.gain,
                ky: f.ky * self.gain,
                ..f.clone()
            }),
        }
    }
}
