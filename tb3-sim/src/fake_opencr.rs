//! The fake OpenCR board (TurtleBot3 firmware): Dynamixel id 200 answering Ping, Read and
//! Write on its control table, turning the twist command into wheel speeds like the firmware,
//! and zeroing the command when the heartbeat byte stops changing for 500 ms.

use lightseek_dxl::device::{ControlTable, Device};
use lightseek_dxl::instruction::PingReply;
use lightseek_dxl::table::opencr;
use lightseek_dxl::{DeviceError, Instruction};
use lightseek_world::{DXL_VELOCITY_UNIT_RADPS, Tb3Plant, XL430_VELOCITY_LIMIT_RAW};

use crate::motor::{MotorTruth, Twist};

/// Firmware version the board reports at address 6.
pub const FIRMWARE_VERSION: u8 = 5;
/// Heartbeat stall after which the firmware zeroes the command.
pub const HEARTBEAT_TIMEOUT_NS: u64 = 500_000_000;
/// Gear-motor speed the firmware derives its limits from (XL430 no-load, rpm).
const MOTOR_RPM: f64 = 61.0;

/// Burger geometry the firmware uses for its kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    pub wheel_radius_m: f64,
    pub wheel_separation_m: f64,
}

impl Geometry {
    /// The firmware's linear limit: wheel rim speed at the motor's rated rpm (~0.2108 m/s).
    pub fn max_linear_mps(&self) -> f64 {
        self.wheel_radius_m * std::f64::consts::TAU * MOTOR_RPM / 60.0
    }

    /// The firmware's angular limit: the linear limit over half the track (~2.635 rad/s).
    pub fn max_angular_radps(&self) -> f64 {
        self.max_linear_mps() / (self.wheel_separation_m / 2.0)
    }

    /// Inverse kinematics in Dynamixel units, truncated and clamped like the firmware.
    pub fn wheel_raw(&self, twist: Twist) -> (i32, i32) {
        let half = twist.angular_radps * self.wheel_separation_m / 2.0;
        let limit = f64::from(XL430_VELOCITY_LIMIT_RAW);
        let raw = |rim_mps: f64| (rim_mps / self.wheel_radius_m / DXL_VELOCITY_UNIT_RADPS).clamp(-limit, limit) as i32;
        (raw(twist.linear_mps - half), raw(twist.linear_mps + half))
    }
}

type Table = ControlTable<{ opencr::TABLE_LEN }>;

/// The board.
#[derive(Debug, Clone)]
pub struct FakeOpencr {
    table: Table,
    geometry: Geometry,
    boot_ns: u64,
    now_ns: u64,
    last_heartbeat: u8,
    last_heartbeat_change_ns: u64,
    /// The firmware starts "not connected" (heartbeat never seen) and zeroes while so.
    connected: bool,
    /// The command in force (already clamped); zero while not connected.
    goal: Twist,
    heartbeat_timeouts: u64,
}

impl FakeOpencr {
    /// A board that booted at `now_ns`.
    pub fn new(geometry: Geometry, now_ns: u64) -> Self {
        let mut table = Table::from_items(opencr::ITEMS).unwrap_or_default();
        let _ = table.set_u16(opencr::MODEL_NUMBER.address, opencr::MODEL);
        let _ = table.set_u8(opencr::FIRMWARE_VERSION.address, FIRMWARE_VERSION);
        let _ = table.set_u8(opencr::ID_ITEM.address, opencr::ID);
        let _ = table.set_u8(opencr::BAUD_RATE.address, 3);
        let _ = table.set_u32(opencr::BATTERY_VOLTAGE.address, 1200);
        let _ = table.set_u32(opencr::BATTERY_PERCENTAGE.address, 10_000);
        // The firmware enables the wheels' torque at boot.
        let _ = table.set_u8(opencr::MOTOR_TORQUE_ENABLE.address, 1);
        Self {
            table,
            geometry,
            boot_ns: now_ns,
            now_ns,
            last_heartbeat: 0,
            last_heartbeat_change_ns: now_ns,
            connected: false,
            goal: Twist::ZERO,
            heartbeat_timeouts: 0,
        }
    }

    pub fn table(&self) -> &Table {
        &self.table
    }

    /// Advances the board's clock: the heartbeat watchdog and `millis`.
    pub fn tick(&mut self, now_ns: u64) {
        self.now_ns = now_ns;
        let millis = (now_ns.saturating_sub(self.boot_ns) / 1_000_000) as u32;
        let _ = self.table.set_u32(opencr::MILLIS.address, millis);
        if self.connected && now_ns.saturating_sub(self.last_heartbeat_change_ns) >= HEARTBEAT_TIMEOUT_NS {
            self.connected = false;
            self.goal = Twist::ZERO;
            self.heartbeat_timeouts += 1;
        }
    }

    /// Times the heartbeat watchdog zeroed the command.
    pub fn heartbeat_timeouts(&self) -> u64 {
        self.heartbeat_timeouts
    }

    fn torque_on(&self) -> bool {
        self.table.get_u8(opencr::MOTOR_TORQUE_ENABLE.address).is_some_and(|t| t != 0)
    }

    fn zeroed(&self) -> bool {
        !self.connected || !self.torque_on()
    }

    /// Wheel speed commands `(left, right)`, forward positive, as the firmware sends them.
    pub fn wheel_command_radps(&self) -> (f64, f64) {
        if self.zeroed() {
            return (0.0, 0.0);
        }
        let (l, r) = self.geometry.wheel_raw(self.goal);
        (f64::from(l) * DXL_VELOCITY_UNIT_RADPS, f64::from(r) * DXL_VELOCITY_UNIT_RADPS)
    }

    /// What the ground truth reports about the command.
    pub fn truth(&self) -> MotorTruth {
        let zeroed = self.zeroed();
        MotorTruth { command: if zeroed { Twist::ZERO } else { self.goal }, zeroed }
    }

    /// Copies the plant's encoders and speeds into the present_* items.
    pub fn update_present(&mut self, plant: &Tb3Plant) {
        let (vl, vr) = plant.present_velocity_raw();
        let (pl, pr) = plant.encoder_ticks();
        let _ = self.table.set_i32(opencr::PRESENT_VELOCITY_LEFT.address, vl);
        let _ = self.table.set_i32(opencr::PRESENT_VELOCITY_RIGHT.address, vr);
        let _ = self.table.set_i32(opencr::PRESENT_POSITION_LEFT.address, pl);
        let _ = self.table.set_i32(opencr::PRESENT_POSITION_RIGHT.address, pr);
    }

    fn after_write(&mut self, address: u16, len: usize) {
        let covers = |item: &lightseek_dxl::table::Item| item.overlaps(address, len);
        if covers(&opencr::HEARTBEAT) {
            let beat = self.table.get_u8(opencr::HEARTBEAT.address).unwrap_or(0);
            if beat != self.last_heartbeat {
                self.last_heartbeat = beat;
                self.last_heartbeat_change_ns = self.now_ns;
                self.connected = true;
            }
        }
        if (covers(&opencr::CMD_VELOCITY_LINEAR_X) || covers(&opencr::CMD_VELOCITY_ANGULAR_Z)) && self.connected {
            let linear = self.table.get_i32(opencr::CMD_VELOCITY_LINEAR_X.address).unwrap_or(0);
            let angular = self.table.get_i32(opencr::CMD_VELOCITY_ANGULAR_Z.address).unwrap_or(0);
            let max_v = self.geometry.max_linear_mps();
            let max_w = self.geometry.max_angular_radps();
            self.goal = Twist {
                linear_mps: (f64::from(linear) / 100.0).clamp(-max_v, max_v),
                angular_radps: (f64::from(angular) / 100.0).clamp(-max_w, max_w),
            };
        }
    }
}

impl Device for FakeOpencr {
    fn id(&self) -> u8 {
        opencr::ID
    }

    fn ping_reply(&self) -> PingReply {
        PingReply { model_number: opencr::MODEL, firmware_version: FIRMWARE_VERSION }
    }

    fn read(&mut self, address: u16, out: &mut [u8]) -> Result<(), DeviceError> {
        self.table.bus_read(address, out)
    }

    fn write(&mut self, address: u16, data: &[u8]) -> Result<(), DeviceError> {
        self.table.bus_write(address, data)?;
        self.after_write(address, data.len());
        Ok(())
    }

    fn supports(&self, instruction: Instruction) -> bool {
        matches!(instruction, Instruction::PING | Instruction::READ | Instruction::WRITE)
    }
}
