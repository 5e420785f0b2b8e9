//! The OpenCR's battery reading to `sensor_msgs/BatteryState`, as turtlebot3_node fills it
//! (design capacity 1.8 Ah, the Burger's LiPo; `present` only above 7 V, since the OpenCR
//! reads about 0 V on USB power alone), except that `percentage` is the fraction 0..1 the
//! message defines (turtlebot3_node puts 0..100 there).

use crate::msg::builtin::{Header, Time};
use crate::msg::sensor::BatteryState;

/// The Burger's pack, Ah.
pub const DESIGN_CAPACITY_AH: f32 = 1.8;
/// At or below this the OpenCR is on USB power: no battery.
pub const PRESENT_ABOVE_V: f64 = 7.0;

/// `/battery_state` from a voltage (V) and the board's charge estimate (0..1; NaN if none).
pub fn battery_state(voltage_v: f64, fraction: f64, stamp: Time) -> BatteryState {
    let present = voltage_v.is_finite() && voltage_v > PRESENT_ABOVE_V;
    BatteryState {
        header: Header { stamp, frame_id: String::new() },
        voltage: voltage_v as f32,
        temperature: f32::NAN,
        current: f32::NAN,
        charge: f32::NAN,
        capacity: f32::NAN,
        design_capacity: DESIGN_CAPACITY_AH,
        percentage: if fraction.is_finite() { fraction.clamp(0.0, 1.0) as f32 } else { f32::NAN },
        power_supply_status: BatteryState::STATUS_UNKNOWN,
        power_supply_health: BatteryState::HEALTH_UNKNOWN,
        power_supply_technology: BatteryState::TECHNOLOGY_LIPO,
        present,
        cell_voltage: Vec::new(),
        cell_temperature: Vec::new(),
        location: String::new(),
        serial_number: String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_pack_and_usb_power() {
        let b = battery_state(12.0, 1.0, Time::default());
        assert_eq!((b.voltage, b.percentage, b.present, b.design_capacity), (12.0, 1.0, true, 1.8));
        assert!(b.current.is_nan());
        let usb = battery_state(5.1, f64::NAN, Time::default());
        assert!(!usb.present && usb.percentage.is_nan());
        assert!(!battery_state(7.0, 0.2, Time::default()).present);
        assert_eq!(battery_state(11.1, 1.7, Time::default()).percentage, 1.0);
    }
}
