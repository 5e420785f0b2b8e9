//! Control-table layouts of the two devices this project drives: the OpenCR board (default
//! motor path, as the TurtleBot3 firmware exposes it) and XL430-W250 wheels addressed
//! directly. Host code uses the addresses; emulators build their [`ControlTable`] from
//! [`opencr::ITEMS`] / [`xl430::ITEMS`].
//!
//! [`ControlTable`]: crate::device::ControlTable

/// Who may change a control-table byte over the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Access {
    /// Not a defined item: reads return whatever is stored (zero), writes are refused.
    #[default]
    Reserved,
    /// Readable; written only by the device itself.
    Read,
    /// Readable and writable by the host.
    ReadWrite,
}

/// One item of a control table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Item {
    /// Name as in the vendor's table, for diagnostics.
    pub name: &'static str,
    /// First address.
    pub address: u16,
    /// Size in bytes (1, 2 or 4).
    pub size: u16,
    /// Access over the bus.
    pub access: Access,
}

impl Item {
    const fn new(name: &'static str, address: u16, size: u16, access: Access) -> Self {
        Self { name, address, size, access }
    }

    /// One past the last address.
    #[must_use]
    pub const fn end(&self) -> u16 {
        self.address.saturating_add(self.size)
    }

    /// True if a write of `len` bytes at `address` touches this item.
    #[must_use]
    pub const fn overlaps(&self, address: u16, len: usize) -> bool {
        (self.address as usize) < (address as usize).saturating_add(len) && self.end() > address
    }
}

/// The OpenCR board running the TurtleBot3 firmware (device id 200, Ping/Read/Write only).
///
/// Layout from the `turtlebot3_node` control table. Address 14 (`micros` there) collides with
/// the firmware's debug mode and is deliberately left out.
pub mod opencr {
    use super::Access::{Read as R, ReadWrite as RW};
    use super::Item;

    /// Bus id the firmware answers to.
    pub const ID: u8 = 200;
    /// Value of [`MODEL_NUMBER`].
    pub const MODEL: u16 = 0x5000;
    /// Bytes the emulated table spans (the firmware's table ends below 256).
    pub const TABLE_LEN: usize = 256;

    /// Model number (the ROS node's connection check reads these 2 bytes).
    pub const MODEL_NUMBER: Item = Item::new("model_number", 0, 2, R);
    /// Model information.
    pub const MODEL_INFORMATION: Item = Item::new("model_information", 2, 4, R);
    /// Firmware version.
    pub const FIRMWARE_VERSION: Item = Item::new("firmware_version", 6, 1, R);
    /// Id (fixed at 200).
    pub const ID_ITEM: Item = Item::new("id", 7, 1, R);
    /// Baud rate (ignored by USB CDC).
    pub const BAUD_RATE: Item = Item::new("baud_rate", 8, 1, R);
    /// Milliseconds since boot, u32.
    pub const MILLIS: Item = Item::new("millis", 10, 4, R);
    /// Device status, i8: -1 when the motors are not connected.
    pub const DEVICE_STATUS: Item = Item::new("device_status", 18, 1, R);
    /// Heartbeat the host increments; the firmware zeroes velocity when it stalls for 500 ms.
    pub const HEARTBEAT: Item = Item::new("heartbeat", 19, 1, RW);
    /// Battery voltage x100, u32.
    pub const BATTERY_VOLTAGE: Item = Item::new("battery_voltage", 42, 4, R);
    /// Battery percentage x100, u32.
    pub const BATTERY_PERCENTAGE: Item = Item::new("battery_percentage", 46, 4, R);
    /// Triggers a gyro recalibration.
    pub const IMU_RE_CALIBRATION: Item = Item::new("imu_re_calibration", 59, 1, RW);
    /// Left wheel velocity, i32 in 0.229 rpm.
    pub const PRESENT_VELOCITY_LEFT: Item = Item::new("present_velocity_left", 128, 4, R);
    /// Right wheel velocity, i32 in 0.229 rpm.
    pub const PRESENT_VELOCITY_RIGHT: Item = Item::new("present_velocity_right", 132, 4, R);
    /// Left wheel position, i32 ticks (4096 per revolution).
    pub const PRESENT_POSITION_LEFT: Item = Item::new("present_position_left", 136, 4, R);
    /// Right wheel position, i32 ticks (4096 per revolution).
    pub const PRESENT_POSITION_RIGHT: Item = Item::new("present_position_right", 140, 4, R);
    /// Wheel torque on/off.
    pub const MOTOR_TORQUE_ENABLE: Item = Item::new("motor_torque_enable", 149, 1, RW);
    /// Commanded forward speed, i32 m/s x100.
    pub const CMD_VELOCITY_LINEAR_X: Item = Item::new("cmd_velocity_linear_x", 150, 4, RW);
    /// Unused by a differential drive, i32.
    pub const CMD_VELOCITY_LINEAR_Y: Item = Item::new("cmd_velocity_linear_y", 154, 4, RW);
    /// Unused by a differential drive, i32.
    pub const CMD_VELOCITY_LINEAR_Z: Item = Item::new("cmd_velocity_linear_z", 158, 4, RW);
    /// Unused by a differential drive, i32.
    pub const CMD_VELOCITY_ANGULAR_X: Item = Item::new("cmd_velocity_angular_x", 162, 4, RW);
    /// Unused by a differential drive, i32.
    pub const CMD_VELOCITY_ANGULAR_Y: Item = Item::new("cmd_velocity_angular_y", 166, 4, RW);
    /// Commanded turn rate, i32 rad/s x100.
    pub const CMD_VELOCITY_ANGULAR_Z: Item = Item::new("cmd_velocity_angular_z", 170, 4, RW);
    /// Left wheel profile acceleration, u32.
    pub const PROFILE_ACCELERATION_LEFT: Item = Item::new("profile_acceleration_left", 174, 4, RW);
    /// Right wheel profile acceleration, u32.
    pub const PROFILE_ACCELERATION_RIGHT: Item = Item::new("profile_acceleration_right", 178, 4, RW);

    /// The velocity command the host sends as one Write: linear x, y, z, angular x, y, z.
    pub const CMD_VELOCITY_ADDRESS: u16 = CMD_VELOCITY_LINEAR_X.address;
    /// Length of that Write.
    pub const CMD_VELOCITY_LEN: u16 = CMD_VELOCITY_ANGULAR_Z.end() - CMD_VELOCITY_LINEAR_X.address;
    /// Start of the block the host polls: millis .. profile_acceleration_right.
    pub const POLL_ADDRESS: u16 = MILLIS.address;
    /// Length of that block (172 bytes).
    pub const POLL_LEN: u16 = PROFILE_ACCELERATION_RIGHT.end() - MILLIS.address;

    /// Every item the emulated board defines.
    pub const ITEMS: &[Item] = &[
        MODEL_NUMBER,
        MODEL_INFORMATION,
        FIRMWARE_VERSION,
        ID_ITEM,
        BAUD_RATE,
        MILLIS,
        DEVICE_STATUS,
        HEARTBEAT,
        Item::new("external_led_1", 20, 1, RW),
        Item::new("external_led_2", 21, 1, RW),
        Item::new("external_led_3", 22, 1, RW),
        Item::new("external_led_4", 23, 1, RW),
        Item::new("button_1", 26, 1, R),
        Item::new("button_2", 27, 1, R),
        Item::new("bumper_1", 28, 1, R),
        Item::new("bumper_2", 29, 1, R),
        Item::new("illumination", 30, 4, R),
        Item::new("ir", 34, 4, R),
        Item::new("sonar", 38, 4, R),
        BATTERY_VOLTAGE,
        BATTERY_PERCENTAGE,
        Item::new("sound", 50, 1, RW),
        IMU_RE_CALIBRATION,
        Item::new("imu_angular_velocity_x", 60, 4, R),
        Item::new("imu_angular_velocity_y", 64, 4, R),
        Item::new("imu_angular_velocity_z", 68, 4, R),
        Item::new("imu_linear_acceleration_x", 72, 4, R),
        Item::new("imu_linear_acceleration_y", 76, 4, R),
        Item::new("imu_linear_acceleration_z", 80, 4, R),
        Item::new("imu_magnetic_x", 84, 4, R),
        Item::new("imu_magnetic_y", 88, 4, R),
        Item::new("imu_magnetic_z", 92, 4, R),
        Item::new("imu_orientation_w", 96, 4, R),
        Item::new("imu_orientation_x", 100, 4, R),
        Item::new("imu_orientation_y", 104, 4, R),
        Item::new("imu_orientation_z", 108, 4, R),
        Item::new("present_current_left", 120, 4, R),
        Item::new("present_current_right", 124, 4, R),
        PRESENT_VELOCITY_LEFT,
        PRESENT_VELOCITY_RIGHT,
        PRESENT_POSITION_LEFT,
        PRESENT_POSITION_RIGHT,
        MOTOR_TORQUE_ENABLE,
        CMD_VELOCITY_LINEAR_X,
        CMD_VELOCITY_LINEAR_Y,
        CMD_VELOCITY_LINEAR_Z,
        CMD_VELOCITY_ANGULAR_X,
        CMD_VELOCITY_ANGULAR_Y,
        CMD_VELOCITY_ANGULAR_Z,
        PROFILE_ACCELERATION_LEFT,
        PROFILE_ACCELERATION_RIGHT,
    ];
}

/// XL430-W250-T servos used as wheels (left id 1, right id 2 on a TurtleBot3).
///
/// Layout from the ROBOTIS e-manual. EEPROM items (addresses below 64) are writable only with
/// torque off; that rule, the bus watchdog and clamping are device semantics for the emulator.
pub mod xl430 {
    use super::Access::{Read as R, ReadWrite as RW};
    use super::Item;

    /// Left wheel id on a TurtleBot3.
    pub const LEFT_ID: u8 = 1;
    /// Right wheel id on a TurtleBot3 (its drive mode is reversed).
    pub const RIGHT_ID: u8 = 2;
    /// Value of [`MODEL_NUMBER`] for the XL430-W250.
    pub const MODEL: u16 = 1060;
    /// Bytes the emulated table spans (RAM items end at 147; indirect items are not emulated).
    pub const TABLE_LEN: usize = 256;
    /// First RAM address; everything below is EEPROM.
    pub const RAM_START: u16 = 64;
    /// Value of [`OPERATING_MODE`] for velocity control.
    pub const OPERATING_MODE_VELOCITY: u8 = 1;
    /// Bit of [`DRIVE_MODE`] that reverses the direction.
    pub const DRIVE_MODE_REVERSE: u8 = 0x01;
    /// Value of [`BAUD_RATE`] for 1 Mbps.
    pub const BAUD_1M: u8 = 3;

    /// Model number.
    pub const MODEL_NUMBER: Item = Item::new("model_number", 0, 2, R);
    /// Model information.
    pub const MODEL_INFORMATION: Item = Item::new("model_information", 2, 4, R);
    /// Firmware version.
    pub const FIRMWARE_VERSION: Item = Item::new("firmware_version", 6, 1, R);
    /// Id.
    pub const ID_ITEM: Item = Item::new("id", 7, 1, RW);
    /// Baud rate code (3 = 1 Mbps).
    pub const BAUD_RATE: Item = Item::new("baud_rate", 8, 1, RW);
    /// Return delay, 2 us units.
    pub const RETURN_DELAY_TIME: Item = Item::new("return_delay_time", 9, 1, RW);
    /// Drive mode (bit 0 reverses the direction).
    pub const DRIVE_MODE: Item = Item::new("drive_mode", 10, 1, RW);
    /// Operating mode (1 = velocity).
    pub const OPERATING_MODE: Item = Item::new("operating_mode", 11, 1, RW);
    /// Velocity limit, 0.229 rpm units (default 265).
    pub const VELOCITY_LIMIT: Item = Item::new("velocity_limit", 44, 4, RW);
    /// Torque on/off.
    pub const TORQUE_ENABLE: Item = Item::new("torque_enable", 64, 1, RW);
    /// Status return level (0 ping only, 1 reads, 2 all).
    pub const STATUS_RETURN_LEVEL: Item = Item::new("status_return_level", 68, 1, RW);
    /// Hardware error bits.
    pub const HARDWARE_ERROR_STATUS: Item = Item::new("hardware_error_status", 70, 1, R);
    /// Bus watchdog, i8: 1..=127 x 20 ms, -1 tripped, write 0 to clear.
    pub const BUS_WATCHDOG: Item = Item::new("bus_watchdog", 98, 1, RW);
    /// Goal velocity, i32 in 0.229 rpm.
    pub const GOAL_VELOCITY: Item = Item::new("goal_velocity", 104, 4, RW);
    /// Present velocity, i32 in 0.229 rpm.
    pub const PRESENT_VELOCITY: Item = Item::new("present_velocity", 128, 4, R);
    /// Present position, i32 ticks (4096 per revolution).
    pub const PRESENT_POSITION: Item = Item::new("present_position", 132, 4, R);

    /// Every item the emulated servo defines.
    pub const ITEMS: &[Item] = &[
        MODEL_NUMBER,
        MODEL_INFORMATION,
        FIRMWARE_VERSION,
        ID_ITEM,
        BAUD_RATE,
        RETURN_DELAY_TIME,
        DRIVE_MODE,
        OPERATING_MODE,
        Item::new("secondary_id", 12, 1, RW),
        Item::new("protocol_type", 13, 1, RW),
        Item::new("homing_offset", 20, 4, RW),
        Item::new("moving_threshold", 24, 4, RW),
        Item::new("temperature_limit", 31, 1, RW),
        Item::new("max_voltage_limit", 32, 2, RW),
        Item::new("min_voltage_limit", 34, 2, RW),
        Item::new("pwm_limit", 36, 2, RW),
        VELOCITY_LIMIT,
        Item::new("max_position_limit", 48, 4, RW),
        Item::new("min_position_limit", 52, 4, RW),
        Item::new("startup_configuration", 60, 1, RW),
        Item::new("shutdown", 63, 1, RW),
        TORQUE_ENABLE,
        Item::new("led", 65, 1, RW),
        STATUS_RETURN_LEVEL,
        Item::new("registered_instruction", 69, 1, R),
        HARDWARE_ERROR_STATUS,
        Item::new("velocity_i_gain", 76, 2, RW),
        Item::new("velocity_p_gain", 78, 2, RW),
        Item::new("position_d_gain", 80, 2, RW),
        Item::new("position_i_gain", 82, 2, RW),
        Item::new("position_p_gain", 84, 2, RW),
        Item::new("feedforward_2nd_gain", 88, 2, RW),
        Item::new("feedforward_1st_gain", 90, 2, RW),
        BUS_WATCHDOG,
        Item::new("goal_pwm", 100, 2, RW),
        GOAL_VELOCITY,
        Item::new("profile_acceleration", 108, 4, RW),
        Item::new("profile_velocity", 112, 4, RW),
        Item::new("goal_position", 116, 4, RW),
        Item::new("realtime_tick", 120, 2, R),
        Item::new("moving", 122, 1, R),
        Item::new("moving_status", 123, 1, R),
        Item::new("present_pwm", 124, 2, R),
        Item::new("present_load", 126, 2, R),
        PRESENT_VELOCITY,
        PRESENT_POSITION,
        Item::new("velocity_trajectory", 136, 4, R),
        Item::new("position_trajectory", 140, 4, R),
        Item::new("present_input_voltage", 144, 2, R),
        Item::new("present_temperature", 146, 1, R),
    ];
}
