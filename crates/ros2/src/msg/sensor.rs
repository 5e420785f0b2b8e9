//! `sensor_msgs`.

use serde::{Deserialize, Serialize};

use super::builtin::Header;
use super::ros_type;

/// `sensor_msgs/JointState`: positions (rad), velocities (rad/s), efforts, by joint name.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, rad.
    pub position: Vec<f64>,
    /// Velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Efforts (empty: not measured).
    pub effort: Vec<f64>,
}
ros_type!(JointState, "sensor_msgs", "JointState");

/// `sensor_msgs/Illuminance`: lux, with the reading's variance (0 = unknown).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Illuminance {
    /// Stamp and the sensor's frame.
    pub header: Header,
    /// Illuminance, lx.
    pub illuminance: f64,
    /// Variance, lx^2.
    pub variance: f64,
}
ros_type!(Illuminance, "sensor_msgs", "Illuminance");

/// `sensor_msgs/BatteryState`. NaN marks a quantity not measured (as the message defines).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BatteryState {
    /// Stamp and frame.
    pub header: Header,
    /// Voltage, V.
    pub voltage: f32,
    /// Temperature, deg C (NaN: not measured).
    pub temperature: f32,
    /// Current, A (NaN: not measured).
    pub current: f32,
    /// Charge, Ah (NaN: not measured).
    pub charge: f32,
    /// Capacity, Ah (NaN: not measured).
    pub capacity: f32,
    /// Design capacity, Ah.
    pub design_capacity: f32,
    /// Charge fraction 0..1 (NaN: not measured).
    pub percentage: f32,
    /// `POWER_SUPPLY_STATUS_*`.
    pub power_supply_status: u8,
    /// `POWER_SUPPLY_HEALTH_*`.
    pub power_supply_health: u8,
    /// `POWER_SUPPLY_TECHNOLOGY_*`.
    pub power_supply_technology: u8,
    /// A battery is present.
    pub present: bool,
    /// Per-cell voltages (empty: not measured).
    pub cell_voltage: Vec<f32>,
    /// Per-cell temperatures (empty: not measured).
    pub cell_temperature: Vec<f32>,
    /// Where the battery is.
    pub location: String,
    /// Its serial number.
    pub serial_number: String,
}
ros_type!(BatteryState, "sensor_msgs", "BatteryState");

impl BatteryState {
    /// `POWER_SUPPLY_STATUS_UNKNOWN`.
    pub const STATUS_UNKNOWN: u8 = 0;
    /// `POWER_SUPPLY_HEALTH_UNKNOWN`.
    pub const HEALTH_UNKNOWN: u8 = 0;
    /// `POWER_SUPPLY_TECHNOLOGY_LIPO`.
    pub const TECHNOLOGY_LIPO: u8 = 3;
}
