//! A fake pair of XL430-W250 wheels (ids 1 left, 2 right) on one bus: velocity mode, drive
//! mode reverse bit, EEPROM lock while torque is on, goal clamped to the velocity limit, the
//! bus watchdog, Sync Read and Sync Write.
//!
//! Mounting: the left motor's positive direction drives the robot forward, the right motor
//! is mirrored (positive drives it backward), as on a TurtleBot3. A host that sets the
//! reverse bit on id 2 therefore sends forward-positive goals to both wheels.

use lightseek_dxl::device::{ControlTable, Device};
use lightseek_dxl::instruction::PingReply;
use lightseek_dxl::table::xl430;
use lightseek_dxl::{DeviceError, Handled, InstructionPacket, handle};
use lightseek_world::{DXL_VELOCITY_UNIT_RADPS, Tb3Plant, XL430_VELOCITY_LIMIT_RAW};

use crate::motor::{MotorTruth, Twist};

/// Firmware version the servos report.
pub const FIRMWARE_VERSION: u8 = 46;
/// Bus watchdog unit.
pub const WATCHDOG_UNIT_NS: u64 = 20_000_000;
/// Value of the bus watchdog item once tripped (-1 as i8).
pub const WATCHDOG_TRIPPED: u8 = 0xFF;

type Table = ControlTable<{ xl430::TABLE_LEN }>;

/// Which side of the robot a servo drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// One servo.
#[derive(Debug, Clone)]
pub struct FakeXl430 {
    table: Table,
    side: Side,
    tripped: bool,
}

fn byte_at(address: u16, data: &[u8], item: &lightseek_dxl::table::Item) -> Option<u8> {
    let offset = usize::from(item.address.checked_sub(address)?);
    data.get(offset).copied()
}

impl FakeXl430 {
    pub fn new(id: u8, side: Side) -> Self {
        let mut table = Table::from_items(xl430::ITEMS).unwrap_or_default();
        let _ = table.set_u16(xl430::MODEL_NUMBER.address, xl430::MODEL);
        let _ = table.set_u8(xl430::FIRMWARE_VERSION.address, FIRMWARE_VERSION);
        let _ = table.set_u8(xl430::ID_ITEM.address, id);
        let _ = table.set_u8(xl430::BAUD_RATE.address, xl430::BAUD_1M);
        let _ = table.set_u8(xl430::OPERATING_MODE.address, xl430::OPERATING_MODE_VELOCITY);
        let _ = table.set_i32(xl430::VELOCITY_LIMIT.address, XL430_VELOCITY_LIMIT_RAW);
        let _ = table.set_u8(xl430::STATUS_RETURN_LEVEL.address, 2);
        Self { table, side, tripped: false }
    }

    pub fn table(&self) -> &Table {
        &self.table
    }

    pub fn tripped(&self) -> bool {
        self.tripped
    }

    fn u8_item(&self, item: &lightseek_dxl::table::Item) -> u8 {
        self.table.get_u8(item.address).unwrap_or(0)
    }

    pub fn torque_on(&self) -> bool {
        self.u8_item(&xl430::TORQUE_ENABLE) != 0
    }

    fn reversed(&self) -> bool {
        self.u8_item(&xl430::DRIVE_MODE) & xl430::DRIVE_MODE_REVERSE != 0
    }

    /// +1 if a positive register value turns the wheel forward, -1 otherwise.
    fn forward_sign(&self) -> i32 {
        let mirrored = self.side == Side::Right;
        if mirrored != self.reversed() { -1 } else { 1 }
    }

    /// True if the servo is holding its wheel at zero (torque off, tripped, not velocity mode).
    pub fn zeroed(&self) -> bool {
        !self.torque_on()
            || self.tripped
            || self.u8_item(&xl430::OPERATING_MODE) != xl430::OPERATING_MODE_VELOCITY
    }

    /// Forward wheel speed command in Dynamixel units, after the velocity limit.
    pub fn forward_raw(&self) -> i32 {
        if self.zeroed() {
            return 0;
        }
        let limit = self.table.get_i32(xl430::VELOCITY_LIMIT.address).unwrap_or(XL430_VELOCITY_LIMIT_RAW).abs();
        let goal = self.table.get_i32(xl430::GOAL_VELOCITY.address).unwrap_or(0).clamp(-limit, limit);
        goal * self.forward_sign()
    }

    /// Checks the watchdog: trips if torque is on, it is armed, and the bus has been quiet
    /// for its period. Returns true on the trip.
    fn check_watchdog(&mut self, quiet_ns: u64) -> bool {
        let units = self.u8_item(&xl430::BUS_WATCHDOG);
        if self.tripped || !self.torque_on() || units == 0 || units > 127 {
            return false;
        }
        if quiet_ns < u64::from(units) * WATCHDOG_UNIT_NS {
            return false;
        }
        self.tripped = true;
        let _ = self.table.set_u8(xl430::BUS_WATCHDOG.address, WATCHDOG_TRIPPED);
        let _ = self.table.set_i32(xl430::GOAL_VELOCITY.address, 0);
        true
    }

    /// Copies this wheel's encoder and speed (`forward` sense) into the present items.
    fn update_present(&mut self, forward_ticks: i32, forward_velocity_raw: i32) {
        let sign = self.forward_sign();
        let _ = self.table.set_i32(xl430::PRESENT_POSITION.address, forward_ticks.wrapping_mul(sign));
        let _ = self.table.set_i32(xl430::PRESENT_VELOCITY.address, forward_velocity_raw.wrapping_mul(sign));
    }
}

impl Device for FakeXl430 {
    fn id(&self) -> u8 {
        self.u8_item(&xl430::ID_ITEM)
    }

    fn ping_reply(&self) -> PingReply {
        PingReply { model_number: xl430::MODEL, firmware_version: FIRMWARE_VERSION }
    }

    fn read(&mut self, address: u16, out: &mut [u8]) -> Result<(), DeviceError> {
        self.table.bus_read(address, out)
    }

    fn write(&mut self, address: u16, data: &[u8]) -> Result<(), DeviceError> {
        if address < xl430::RAM_START && self.torque_on() {
            return Err(DeviceError::Access);
        }
        let watchdog = byte_at(address, data, &xl430::BUS_WATCHDOG);
        match watchdog {
            Some(0) => {}
            Some(_) if self.tripped => return Err(DeviceError::DataRange),
            Some(v) if v > 127 => return Err(DeviceError::DataRange),
            _ => {}
        }
        if self.tripped && xl430::GOAL_VELOCITY.overlaps(address, data.len()) {
            return Err(DeviceError::DataRange);
        }
        self.table.bus_write(address, data)?;
        if watchdog == Some(0) {
            self.tripped = false;
        }
        Ok(())
    }
}

/// Both wheels and the bus they share.
#[derive(Debug, Clone)]
pub struct FakeXl430Pair {
    wheels: [FakeXl430; 2],
    wheel_radius_m: f64,
    wheel_separation_m: f64,
    last_instruction_ns: u64,
    trips: u64,
}

impl FakeXl430Pair {
    pub fn new(wheel_radius_m: f64, wheel_separation_m: f64, now_ns: u64) -> Self {
        Self {
            wheels: [FakeXl430::new(xl430::LEFT_ID, Side::Left), FakeXl430::new(xl430::RIGHT_ID, Side::Right)],
            wheel_radius_m,
            wheel_separation_m,
            last_instruction_ns: now_ns,
            trips: 0,
        }
    }

    pub fn wheels(&self) -> &[FakeXl430; 2] {
        &self.wheels
    }

    /// Bus watchdog trips so far.
    pub fn trips(&self) -> u64 {
        self.trips
    }

    /// Answers one instruction packet; any instruction on the bus feeds the watchdogs.
    pub fn handle(
        &mut self,
        packet: &InstructionPacket<'_>,
        now_ns: u64,
        out: &mut [u8],
    ) -> Result<Handled, lightseek_dxl::EncodeError> {
        self.last_instruction_ns = now_ns;
        handle(packet, &mut self.wheels, out)
    }

    /// Advances the watchdogs.
    pub fn tick(&mut self, now_ns: u64) {
        let quiet = now_ns.saturating_sub(self.last_instruction_ns);
        for wheel in &mut self.wheels {
            if wheel.check_watchdog(quiet) {
                self.trips += 1;
            }
        }
    }

    /// Wheel speed commands `(left, right)`, forward positive.
    pub fn wheel_command_radps(&self) -> (f64, f64) {
        let [l, r] = &self.wheels;
        (f64::from(l.forward_raw()) * DXL_VELOCITY_UNIT_RADPS, f64::from(r.forward_raw()) * DXL_VELOCITY_UNIT_RADPS)
    }

    /// The twist the wheel commands amount to, and whether a wheel is held at zero.
    pub fn truth(&self) -> MotorTruth {
        let (l, r) = self.wheel_command_radps();
        let rad = self.wheel_radius_m;
        MotorTruth {
            command: Twist {
                linear_mps: 0.5 * rad * (l + r),
                angular_radps: rad * (r - l) / self.wheel_separation_m,
            },
            zeroed: self.wheels.iter().any(FakeXl430::zeroed),
        }
    }

    /// Copies the plant's encoders and speeds into both servos.
    pub fn update_present(&mut self, plant: &Tb3Plant) {
        let (vl, vr) = plant.present_velocity_raw();
        let (pl, pr) = plant.encoder_ticks();
        let [l, r] = &mut self.wheels;
        l.update_present(pl, vl);
        r.update_present(pr, vr);
    }
}
