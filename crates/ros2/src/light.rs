//! `LightSample` to `sensor_msgs/Illuminance`, with the variance of the sensor model:
//! `(noise_rel * value)^2 + noise_abs^2` (the standard deviation `lightseek-world` draws its
//! noise from, `hypot(noise_rel |I|, noise_abs)`). The defaults are the BH1750 in high
//! resolution (1 %, no floor), the board lightseek ships.

use lightseek_bus::LightSample;

use crate::msg::builtin::{Header, Time};
use crate::msg::sensor::Illuminance;
use crate::names::{LIGHT_FRAME, Names};

/// The light sensor's noise model and scale, validated by the config.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightModel {
    /// lx per raw unit (1 for the BH1750 board, whose value is lux).
    pub lux_per_raw: f64,
    /// Noise standard deviation relative to the reading.
    pub noise_rel: f64,
    /// Noise floor, lx.
    pub noise_abs_lx: f64,
}

impl Default for LightModel {
    fn default() -> Self {
        LightModel { lux_per_raw: 1.0, noise_rel: 0.01, noise_abs_lx: 0.0 }
    }
}

impl LightModel {
    /// `/illuminance` for one sample stamped `stamp`.
    pub fn illuminance(&self, names: &Names, sample: &LightSample, stamp: Time) -> Illuminance {
        let lux = sample.value * self.lux_per_raw;
        let sd = (self.noise_rel * lux.abs()).hypot(self.noise_abs_lx);
        Illuminance {
            header: Header { stamp, frame_id: names.frame(LIGHT_FRAME) },
            illuminance: lux,
            variance: sd * sd,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variance_is_the_sensor_models() {
        let mut s = LightSample::zeroed();
        s.value = 250.0;
        let m = LightModel::default();
        let msg = m.illuminance(&Names::new(""), &s, Time::default());
        assert_eq!(msg.illuminance, 250.0);
        // 1 % of 250 lx = 2.5 lx: variance 6.25 lx^2, as the world's BH1750 model draws it.
        assert!((msg.variance - 6.25).abs() < 1e-12);
        let world = lightseek_world::sensor::LightSensorModel::bh1750_high_res(0);
        assert!((msg.variance.sqrt() - world.noise_std(250.0)).abs() < 1e-12);
        assert_eq!(msg.header.frame_id, "light_sensor_link");
        let floor = LightModel { noise_abs_lx: 4.0, noise_rel: 0.03, ..m };
        // hypot(7.5, 4) = 8.5.
        assert!((floor.illuminance(&Names::new(""), &s, Time::default()).variance - 72.25).abs() < 1e-9);
    }
}
