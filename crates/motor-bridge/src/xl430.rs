//! Two XL430-W250 wheels addressed directly (ids 1 left, 2 right): velocity mode, the right
//! wheel's drive mode reversed so both goal velocities are "forward positive", the servos'
//! bus watchdog armed, Sync Write of goal velocity and Sync Read of velocity + position.

use lightseek_device::{ConnectError, Drive, Readback, WheelDrive};
use lightseek_dxl::command::xl430_goal_raw;
use lightseek_dxl::instruction::{self, PingReply};
use lightseek_dxl::table::xl430;
use lightseek_dxl::units;
use lightseek_tb3::DriveLimits;

use crate::link::{Link, LinkError};
use crate::transport::Transport;

/// Both wheels, in Sync Read answer order.
pub const IDS: [u8; 2] = [xl430::LEFT_ID, xl430::RIGHT_ID];
/// Bus watchdog setting: 10 x 20 ms = 200 ms without an instruction stops the servo.
pub const BUS_WATCHDOG_UNITS: u8 = 10;
/// The bus watchdog value that means "tripped" (-1 as an i8).
const BUS_WATCHDOG_TRIPPED: u8 = 0xFF;
/// Cycles between bus-watchdog checks while healthy (a failed cycle forces one at once).
const WATCHDOG_CHECK_CYCLES: u32 = 5;
/// Present velocity (128) and present position (132).
const STATE_LEN: u16 = 8;

/// The XL430-pair driver.
pub struct Xl430<T> {
    /// The Dynamixel link (the bridge's [`crate::driver::Driver`] closes and reopens its
    /// transport and reads its counters).
    pub(crate) link: Link<T>,
    limits: DriveLimits,
    cycles_to_check: u32,
    /// Times a tripped bus watchdog was cleared.
    pub watchdog_clears: u64,
}

impl<T: Transport> Xl430<T> {
    /// The driver on `link`; it never commands beyond `limits`.
    pub fn new(link: Link<T>, limits: DriveLimits) -> Self {
        Self { link, limits, cycles_to_check: 0, watchdog_clears: 0 }
    }

    fn write(&mut self, id: u8, address: u16, data: &[u8]) -> Result<(), LinkError> {
        self.link.transact(|b| instruction::write(b, id, address, data), id, 0).map(|_| ())
    }

    fn sync_write_goals(&mut self, left: i32, right: i32) -> Result<(), LinkError> {
        let (l, r) = (left.to_le_bytes(), right.to_le_bytes());
        let entries = [(xl430::LEFT_ID, &l[..]), (xl430::RIGHT_ID, &r[..])];
        self.link.send(|b| instruction::sync_write(b, xl430::GOAL_VELOCITY.address, xl430::GOAL_VELOCITY.size, entries))
    }

    /// Checks the servos' bus watchdog every few cycles, or at once after a failed cycle, and
    /// clears and re-arms it where it tripped. Returns how many wheels were cleared.
    ///
    /// # Errors
    /// The failed transaction.
    pub fn check_watchdogs(&mut self, after_failure: bool) -> Result<u32, LinkError> {
        if !after_failure && self.cycles_to_check > 0 {
            self.cycles_to_check -= 1;
            return Ok(0);
        }
        self.link.send(|b| instruction::sync_read(b, xl430::BUS_WATCHDOG.address, 1, &IDS))?;
        let mut tripped = [false; 2];
        for (slot, id) in tripped.iter_mut().zip(IDS) {
            *slot = self.link.receive(id, 1)?.data().first() == Some(&BUS_WATCHDOG_TRIPPED);
        }
        let mut cleared = 0;
        for (was_tripped, id) in tripped.into_iter().zip(IDS) {
            if was_tripped {
                tracing::warn!(id, "XL430 bus watchdog had tripped; clearing and re-arming it");
                self.write(id, xl430::BUS_WATCHDOG.address, &[0])?;
                self.write(id, xl430::BUS_WATCHDOG.address, &[BUS_WATCHDOG_UNITS])?;
                cleared += 1;
                self.watchdog_clears += 1;
            }
        }
        self.cycles_to_check = WATCHDOG_CHECK_CYCLES;
        Ok(cleared)
    }
}

impl<T: Transport> WheelDrive for Xl430<T> {
    type Error = LinkError;

    /// Pings both wheels (model check), then with torque off sets velocity mode and the drive
    /// direction, clears and arms the bus watchdog, zeroes the goal and enables torque.
    fn connect(&mut self, reconnect: bool) -> Result<(), ConnectError<LinkError>> {
        if reconnect && let Err(e) = self.sync_write_goals(0, 0) {
            // Best effort: the pings below report a dead link.
            tracing::debug!("zero before the reconnect check failed: {e}");
        }
        for id in IDS {
            let reply = self.link.transact(|b| instruction::ping(b, id), id, 3)?;
            let found = PingReply::parse(reply.data()).map(|p| p.model_number).unwrap_or(0);
            if found != xl430::MODEL {
                return Err(ConnectError::WrongModel { id, found, expected: xl430::MODEL });
            }
        }
        for id in IDS {
            self.write(id, xl430::TORQUE_ENABLE.address, &[0])?;
            self.write(id, xl430::OPERATING_MODE.address, &[xl430::OPERATING_MODE_VELOCITY])?;
            let reply = self.link.transact(
                |b| instruction::read(b, id, xl430::DRIVE_MODE.address, xl430::DRIVE_MODE.size),
                id,
                1,
            )?;
            let current = reply.data().first().copied().unwrap_or(0);
            // TB3's right wheel is mounted mirrored: reverse it so + is forward on both.
            let wanted = if id == xl430::RIGHT_ID {
                current | xl430::DRIVE_MODE_REVERSE
            } else {
                current & !xl430::DRIVE_MODE_REVERSE
            };
            self.write(id, xl430::DRIVE_MODE.address, &[wanted])?;
            self.write(id, xl430::BUS_WATCHDOG.address, &[0])?;
            self.write(id, xl430::BUS_WATCHDOG.address, &[BUS_WATCHDOG_UNITS])?;
            self.write(id, xl430::GOAL_VELOCITY.address, &0i32.to_le_bytes())?;
            self.write(id, xl430::TORQUE_ENABLE.address, &[1])?;
        }
        self.cycles_to_check = WATCHDOG_CHECK_CYCLES;
        Ok(())
    }

    /// Sync Write of both goal velocities (no reply by protocol): the XL430 path takes the
    /// command's wheel speeds.
    fn write_command(&mut self, drive: &Drive) -> Result<u64, LinkError> {
        let (left, right) = xl430_goal_raw(drive.wheels, &self.limits);
        self.sync_write_goals(left, right)?;
        Ok(self.link.last_write_ns())
    }

    /// The bus-watchdog check ([`Xl430::check_watchdogs`]).
    fn service(&mut self, _now_ns: u64, after_failure: bool) -> Result<(), LinkError> {
        self.check_watchdogs(after_failure).map(|_| ())
    }

    /// Present velocity and position of both wheels (Sync Read, answered in id order).
    fn read_state(&mut self) -> Result<Readback, LinkError> {
        self.link.send(|b| instruction::sync_read(b, xl430::PRESENT_VELOCITY.address, STATE_LEN, &IDS))?;
        let left = self.link.receive(xl430::LEFT_ID, usize::from(STATE_LEN))?;
        let right = self.link.receive(xl430::RIGHT_ID, usize::from(STATE_LEN))?;
        Ok(Readback {
            left_radps: units::velocity_raw_to_radps(left.i32_at(0)),
            right_radps: units::velocity_raw_to_radps(right.i32_at(0)),
            left_ticks: left.i32_at(4),
            right_ticks: right.i32_at(4),
        })
    }

    /// Zero goal velocity, then torque off on both; everything is attempted.
    fn stop(&mut self) -> Result<(), LinkError> {
        let zero = self.sync_write_goals(0, 0);
        let left = self.write(xl430::LEFT_ID, xl430::TORQUE_ENABLE.address, &[0]);
        let right = self.write(xl430::RIGHT_ID, xl430::TORQUE_ENABLE.address, &[0]);
        zero.and(left).and(right)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::mem::MemTransport;
    use lightseek_dxl::device::ControlTable;
    use lightseek_dxl::{Packet, Parser, handle};
    use lightseek_tb3::{Twist, WheelSpeeds};
    use std::cell::RefCell;
    use std::rc::Rc;
    use std::time::Duration;

    type Table = ControlTable<{ xl430::TABLE_LEN }>;

    fn servo(id: u8, model: u16) -> Table {
        let mut t = match Table::from_items(xl430::ITEMS) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert!(t.set_u16(0, model).and(t.set_u8(7, id)).and(t.set_u8(10, 0x04)).is_ok());
        t
    }

    fn pair(model: u16) -> (Xl430<MemTransport>, Rc<RefCell<[Table; 2]>>) {
        let tables = Rc::new(RefCell::new([servo(1, model), servo(2, model)]));
        let shared = Rc::clone(&tables);
        let mut parser: Parser<256> = Parser::new();
        let transport = MemTransport::new(Box::new(move |bytes, _| {
            let mut out = Vec::new();
            let mut tables = shared.borrow_mut();
            parser.push_slice(bytes, |p| {
                if let Packet::Instruction(p) = p {
                    let mut buf = [0u8; 256];
                    if let Ok(h) = handle(&p, &mut tables[..], &mut buf) {
                        out.extend_from_slice(&buf[..h.reply_len]);
                    }
                }
            });
            out
        }));
        (Xl430::new(Link::new(transport, Duration::from_millis(5)), DriveLimits::TB3_BURGER), tables)
    }

    /// Wheel speeds; the twist is left at zero, so the test shows the wheel speeds are used.
    fn wheels(l: f64, r: f64) -> Drive {
        Drive { twist: Twist::default(), wheels: WheelSpeeds { left_radps: l, right_radps: r } }
    }

    #[test]
    fn connect_configures_both_wheels() {
        let (mut d, tables) = pair(xl430::MODEL);
        assert!(d.connect(false).is_ok());
        let t = tables.borrow();
        for (i, table) in t.iter().enumerate() {
            assert_eq!(table.get_u8(11), Some(1), "velocity mode on wheel {i}");
            assert_eq!(table.get_u8(98), Some(BUS_WATCHDOG_UNITS));
            assert_eq!(table.get_u8(64), Some(1));
        }
        assert_eq!(t[0].get_u8(10), Some(0x04), "left: other drive-mode bits kept, not reversed");
        assert_eq!(t[1].get_u8(10), Some(0x05), "right: reversed");
        drop(t);
        let (mut d, _) = pair(1200);
        assert!(matches!(d.connect(false), Err(ConnectError::WrongModel { id: 1, found: 1200, .. })));
    }

    #[test]
    fn goals_readback_watchdog_clear_and_stop() {
        let (mut d, tables) = pair(xl430::MODEL);
        assert!(d.connect(false).is_ok());
        assert!(d.write_command(&wheels(2.0, -3.0)).is_ok());
        assert_eq!(tables.borrow()[0].get_i32(104), Some(83));
        assert_eq!(tables.borrow()[1].get_i32(104), Some(-125));
        {
            let mut t = tables.borrow_mut();
            assert!(t[1].set_i32(128, 50).and(t[1].set_i32(132, -7)).is_ok());
        }
        match d.read_state() {
            Ok(r) => {
                assert_eq!((r.left_ticks, r.right_ticks), (0, -7));
                assert!((r.right_radps - units::velocity_raw_to_radps(50)).abs() < 1e-12);
            }
            Err(e) => panic!("{e}"),
        }
        assert!(tables.borrow_mut()[1].set_u8(98, BUS_WATCHDOG_TRIPPED).is_ok());
        assert!(matches!(d.check_watchdogs(false), Ok(0)), "not checked every cycle");
        assert!(matches!(d.check_watchdogs(true), Ok(1)), "checked after a failure");
        assert_eq!(tables.borrow()[1].get_u8(98), Some(BUS_WATCHDOG_UNITS));
        assert!(d.stop().is_ok());
        for t in tables.borrow().iter() {
            assert_eq!((t.get_i32(104), t.get_u8(64)), (Some(0), Some(0)));
        }
    }
}
