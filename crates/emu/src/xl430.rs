//! A fake pair of XL430-W250-T wheels (ids 1 left, 2 right) on one bus: velocity mode, drive
//! mode reverse bit, EEPROM lock while torque is on, goal held within the velocity limit, the
//! bus watchdog, Sync Read and Sync Write.
//!
//! Mounting: the left motor's positive direction drives the robot forward, the right motor
//! is mirrored (positive drives it backward), as on a TurtleBot3. A host that sets the
//! reverse bit on id 2 therefore sends forward-positive goals to both wheels.

use lightseek_dxl::device::{ControlTable, Device, TableError, WrittenRange};
use lightseek_dxl::instruction::PingReply;
use lightseek_dxl::table::{Item, xl430};
use lightseek_dxl::{DeviceError, Handled, InstructionPacket, handle};
use lightseek_tb3::{DiffDriveGeometry, MotorKind, WheelSpeeds, XL430_VELOCITY_LIMIT_RAW, wheels_to_twist};

use crate::device::{MotorDevice, MotorTruth, PresentWheels};
use crate::error::EmuError;
use crate::firmware::raw_to_wheels;

/// Firmware version the servos report.
pub const FIRMWARE_VERSION: u8 = 46;
/// Bus watchdog unit.
pub const WATCHDOG_UNIT_NS: u64 = 20_000_000;
/// Value of the bus watchdog item once tripped (-1 as i8).
pub const WATCHDOG_TRIPPED: u8 = 0xFF;

/// A servo's control table.
pub type Xl430Table = ControlTable<{ xl430::TABLE_LEN }>;

/// The goal velocity a servo runs with: its goal register held within its velocity limit
/// register (both raw 0.229 rpm units; the limit's sign is ignored).
#[must_use]
pub fn limit_goal(goal_raw: i32, limit_raw: i32) -> i32 {
    let limit = limit_raw.saturating_abs();
    goal_raw.clamp(-limit, limit)
}

/// Which side of the robot a servo drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Id 1, mounted so that positive drives forward.
    Left,
    /// Id 2, mounted mirrored.
    Right,
}

impl Side {
    fn device(self) -> &'static str {
        match self {
            Side::Left => "XL430 left",
            Side::Right => "XL430 right",
        }
    }
}

/// One servo.
#[derive(Debug, Clone)]
pub struct FakeXl430 {
    table: Xl430Table,
    side: Side,
    tripped: bool,
}

fn byte_at(address: u16, data: &[u8], item: &Item) -> Option<u8> {
    let offset = usize::from(item.address.checked_sub(address)?);
    data.get(offset).copied()
}

impl FakeXl430 {
    /// A servo with the factory settings a TB3 ships with (velocity mode, 1 Mbps, velocity
    /// limit 265), torque off, answering as `id`.
    ///
    /// # Errors
    /// [`EmuError::Table`] if the control-table layout cannot hold the factory values.
    pub fn new(id: u8, side: Side) -> Result<Self, EmuError> {
        let error = |item: &Item| {
            let item = item.name;
            move |source| EmuError::Table { device: side.device(), item, source }
        };
        let mut table = Xl430Table::from_items(xl430::ITEMS).map_err(error(&xl430::MODEL_NUMBER))?;
        table.set_u16(xl430::MODEL_NUMBER.address, xl430::MODEL).map_err(error(&xl430::MODEL_NUMBER))?;
        let u8_items = [
            (xl430::FIRMWARE_VERSION, FIRMWARE_VERSION),
            (xl430::ID_ITEM, id),
            (xl430::BAUD_RATE, xl430::BAUD_1M),
            (xl430::OPERATING_MODE, xl430::OPERATING_MODE_VELOCITY),
            (xl430::STATUS_RETURN_LEVEL, 2),
        ];
        for (item, value) in u8_items {
            table.set_u8(item.address, value).map_err(error(&item))?;
        }
        table
            .set_i32(xl430::VELOCITY_LIMIT.address, XL430_VELOCITY_LIMIT_RAW)
            .map_err(error(&xl430::VELOCITY_LIMIT))?;
        Ok(Self { table, side, tripped: false })
    }

    fn table_error(&self, item: &Item) -> impl FnOnce(TableError) -> EmuError {
        let (device, item) = (self.side.device(), item.name);
        move |source| EmuError::Table { device, item, source }
    }

    /// The control table.
    pub fn table(&self) -> &Xl430Table {
        &self.table
    }

    /// The servo's own view of its table (access rights ignored): for a test that presets
    /// an item, such as other drive-mode bits.
    pub fn table_mut(&mut self) -> &mut Xl430Table {
        &mut self.table
    }

    /// True while the bus watchdog holds the servo (until the host writes 0 to it).
    pub fn tripped(&self) -> bool {
        self.tripped
    }

    fn u8_item(&self, item: &Item) -> u8 {
        self.table.get_u8(item.address).unwrap_or(0)
    }

    /// True when torque is enabled.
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
        !self.torque_on() || self.tripped || self.u8_item(&xl430::OPERATING_MODE) != xl430::OPERATING_MODE_VELOCITY
    }

    /// Forward wheel speed command in Dynamixel units, after the velocity limit.
    pub fn forward_raw(&self) -> i32 {
        if self.zeroed() {
            return 0;
        }
        let limit = self.table.get_i32(xl430::VELOCITY_LIMIT.address).unwrap_or(XL430_VELOCITY_LIMIT_RAW);
        let goal = self.table.get_i32(xl430::GOAL_VELOCITY.address).unwrap_or(0);
        limit_goal(goal, limit) * self.forward_sign()
    }

    /// Trips the bus watchdog now, as a quiet bus would: the item reads -1, the goal is
    /// zeroed, and goal writes are refused until the host writes 0 to the watchdog.
    ///
    /// # Errors
    /// [`EmuError::Table`] if the servo cannot update its own table.
    pub fn trip_watchdog(&mut self) -> Result<(), EmuError> {
        self.tripped = true;
        self.table
            .set_u8(xl430::BUS_WATCHDOG.address, WATCHDOG_TRIPPED)
            .map_err(self.table_error(&xl430::BUS_WATCHDOG))?;
        self.table.set_i32(xl430::GOAL_VELOCITY.address, 0).map_err(self.table_error(&xl430::GOAL_VELOCITY))
    }

    /// Checks the watchdog: trips if torque is on, it is armed, and the bus has been quiet
    /// for its period. Returns true on the trip.
    fn check_watchdog(&mut self, quiet_ns: u64) -> Result<bool, EmuError> {
        let units = self.u8_item(&xl430::BUS_WATCHDOG);
        if self.tripped || !self.torque_on() || units == 0 || units > 127 {
            return Ok(false);
        }
        if quiet_ns < u64::from(units) * WATCHDOG_UNIT_NS {
            return Ok(false);
        }
        self.trip_watchdog()?;
        Ok(true)
    }

    /// Copies this wheel's encoder and speed (`forward` sense) into the present items.
    fn update_present(&mut self, forward_ticks: i32, forward_velocity_raw: i32) -> Result<(), EmuError> {
        let sign = self.forward_sign();
        let position = forward_ticks.wrapping_mul(sign);
        let velocity = forward_velocity_raw.wrapping_mul(sign);
        self.table
            .set_i32(xl430::PRESENT_POSITION.address, position)
            .map_err(self.table_error(&xl430::PRESENT_POSITION))?;
        self.table
            .set_i32(xl430::PRESENT_VELOCITY.address, velocity)
            .map_err(self.table_error(&xl430::PRESENT_VELOCITY))
    }
}

impl Device for FakeXl430 {
    fn id(&self) -> u8 {
        self.u8_item(&xl430::ID_ITEM)
    }

    fn ping_reply(&self) -> PingReply {
        PingReply {
            model_number: self.table.get_u16(xl430::MODEL_NUMBER.address).unwrap_or(0),
            firmware_version: FIRMWARE_VERSION,
        }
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
    last_instruction_ns: u64,
    trips: u64,
}

impl FakeXl430Pair {
    /// Wheels 1 (left) and 2 (right) with factory settings, powered up at `now_ns`.
    ///
    /// # Errors
    /// [`EmuError::Table`] if a servo's table cannot hold its factory values.
    pub fn new(now_ns: u64) -> Result<Self, EmuError> {
        Ok(Self {
            wheels: [FakeXl430::new(xl430::LEFT_ID, Side::Left)?, FakeXl430::new(xl430::RIGHT_ID, Side::Right)?],
            last_instruction_ns: now_ns,
            trips: 0,
        })
    }

    /// Left and right servo.
    pub fn wheels(&self) -> &[FakeXl430; 2] {
        &self.wheels
    }

    /// Left and right servo, for a test that presets or trips one.
    pub fn wheels_mut(&mut self) -> &mut [FakeXl430; 2] {
        &mut self.wheels
    }

    /// Bus watchdog trips so far.
    pub fn trips(&self) -> u64 {
        self.trips
    }
}

impl MotorDevice for FakeXl430Pair {
    fn kind(&self) -> MotorKind {
        MotorKind::Xl430
    }

    /// Any instruction on the bus feeds both watchdogs.
    fn handle(&mut self, packet: &InstructionPacket<'_>, now_ns: u64, out: &mut [u8]) -> Result<Handled, EmuError> {
        self.last_instruction_ns = now_ns;
        Ok(handle(packet, &mut self.wheels, out)?)
    }

    fn tick(&mut self, now_ns: u64) -> Result<(), EmuError> {
        let quiet = now_ns.saturating_sub(self.last_instruction_ns);
        for wheel in &mut self.wheels {
            if wheel.check_watchdog(quiet)? {
                self.trips += 1;
            }
        }
        Ok(())
    }

    fn wheel_command(&self) -> WheelSpeeds {
        let [l, r] = &self.wheels;
        raw_to_wheels(l.forward_raw(), r.forward_raw())
    }

    /// The twist the wheel commands amount to on a Burger, and whether a wheel is held.
    fn truth(&self) -> MotorTruth {
        MotorTruth {
            command: wheels_to_twist(self.wheel_command(), &DiffDriveGeometry::TB3_BURGER),
            zeroed: self.wheels.iter().any(FakeXl430::zeroed),
        }
    }

    fn update_present(&mut self, present: PresentWheels) -> Result<(), EmuError> {
        let [l, r] = &mut self.wheels;
        l.update_present(present.left_ticks, present.left_velocity_raw)?;
        r.update_present(present.right_ticks, present.right_velocity_raw)
    }

    fn is_command(&self, range: WrittenRange) -> bool {
        xl430::GOAL_VELOCITY.overlaps(range.address, usize::from(range.len))
    }

    fn watchdog_events(&self) -> u64 {
        self.trips
    }
}
