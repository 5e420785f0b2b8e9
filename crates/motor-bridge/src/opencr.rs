//! The OpenCR board (id 200, TurtleBot3 firmware): twist commands as one 24-byte Write at
//! 150, the heartbeat byte at 19 every 100 ms (the firmware's own watchdog), present
//! velocity and position read back as 16 bytes at 128.

use lightseek_device::{BatteryReading, ConnectError, Drive, Readback, WheelDrive};
use lightseek_dxl::command::opencr_twist_raw;
use lightseek_dxl::table::opencr;
use lightseek_dxl::{instruction, units};
use lightseek_tb3::DriveLimits;

use crate::link::{Link, LinkError};
use crate::transport::Transport;

/// How often the heartbeat byte changes (the firmware zeroes the wheels after 500 ms).
pub const HEARTBEAT_PERIOD_NS: u64 = 100_000_000;
/// The battery registers, read together: voltage (42) and percentage (46), both x100.
const BATTERY_LEN: u16 = opencr::BATTERY_PERCENTAGE.end() - opencr::BATTERY_VOLTAGE.address;
/// Bytes read back each cycle: velocity left/right, position left/right.
const STATE_LEN: u16 = opencr::PRESENT_POSITION_RIGHT.end() - opencr::PRESENT_VELOCITY_LEFT.address;

/// The OpenCR driver.
pub struct OpenCr<T> {
    /// The Dynamixel link (the bridge's [`crate::driver::Driver`] closes and reopens its
    /// transport and reads its counters).
    pub(crate) link: Link<T>,
    limits: DriveLimits,
    heartbeat: u8,
    next_heartbeat_ns: u64,
}

impl<T: Transport> OpenCr<T> {
    /// The driver on `link`; it never commands beyond `limits`.
    pub fn new(link: Link<T>, limits: DriveLimits) -> Self {
        Self { link, limits, heartbeat: 0, next_heartbeat_ns: 0 }
    }

    fn write(&mut self, address: u16, data: &[u8]) -> Result<(), LinkError> {
        self.link.transact(|b| instruction::write(b, opencr::ID, address, data), opencr::ID, 0).map(|_| ())
    }

    fn write_raw(&mut self, linear: i32, angular: i32) -> Result<(), LinkError> {
        let mut payload = [0u8; opencr::CMD_VELOCITY_LEN as usize];
        payload[..4].copy_from_slice(&linear.to_le_bytes());
        payload[20..].copy_from_slice(&angular.to_le_bytes());
        self.write(opencr::CMD_VELOCITY_ADDRESS, &payload)
    }

    fn write_heartbeat(&mut self, beat: u8) -> Result<(), LinkError> {
        self.write(opencr::HEARTBEAT.address, &[beat])
    }
}

impl<T: Transport> WheelDrive for OpenCr<T> {
    type Error = LinkError;

    /// Checks the model number, zeroes the command and enables torque. After a reconnect the
    /// zero goes out first, before anything else.
    fn connect(&mut self, reconnect: bool) -> Result<(), ConnectError<LinkError>> {
        if reconnect && let Err(e) = self.write_raw(0, 0) {
            // Best effort: the model check below reports a dead link.
            tracing::debug!("zero before the reconnect check failed: {e}");
        }
        let reply = self.link.transact(
            |b| instruction::read(b, opencr::ID, opencr::MODEL_NUMBER.address, opencr::MODEL_NUMBER.size),
            opencr::ID,
            usize::from(opencr::MODEL_NUMBER.size),
        )?;
        let found = match reply.data() {
            [lo, hi] => u16::from_le_bytes([*lo, *hi]),
            _ => 0,
        };
        if found != opencr::MODEL {
            return Err(ConnectError::WrongModel { id: opencr::ID, found, expected: opencr::MODEL });
        }
        self.write_raw(0, 0)?;
        self.write(opencr::MOTOR_TORQUE_ENABLE.address, &[1])?;
        self.next_heartbeat_ns = 0;
        Ok(())
    }

    /// Writes the twist (the OpenCR path takes the command's twist, not its wheel speeds).
    fn write_command(&mut self, drive: &Drive) -> Result<u64, LinkError> {
        let (linear, angular) = opencr_twist_raw(drive.twist, &self.limits);
        self.write_raw(linear, angular)?;
        Ok(self.link.last_write_ns())
    }

    /// Bumps the heartbeat when due.
    fn service(&mut self, now_ns: u64, _after_failure: bool) -> Result<(), LinkError> {
        if now_ns < self.next_heartbeat_ns {
            return Ok(());
        }
        let beat = self.heartbeat.wrapping_add(1);
        self.write_heartbeat(beat)?;
        self.heartbeat = beat;
        let next = self.next_heartbeat_ns.saturating_add(HEARTBEAT_PERIOD_NS);
        // Fell behind (errors, overruns): restart the rhythm from now instead of bursting.
        self.next_heartbeat_ns = if next > now_ns { next } else { now_ns.saturating_add(HEARTBEAT_PERIOD_NS) };
        Ok(())
    }

    /// Present velocity and position of both wheels.
    fn read_state(&mut self) -> Result<Readback, LinkError> {
        let reply = self.link.transact(
            |b| instruction::read(b, opencr::ID, opencr::PRESENT_VELOCITY_LEFT.address, STATE_LEN),
            opencr::ID,
            usize::from(STATE_LEN),
        )?;
        Ok(Readback {
            left_radps: units::velocity_raw_to_radps(reply.i32_at(0)),
            right_radps: units::velocity_raw_to_radps(reply.i32_at(4)),
            left_ticks: reply.i32_at(8),
            right_ticks: reply.i32_at(12),
        })
    }

    /// `battery_voltage` and `battery_percentage` in one read (the firmware's units: V x 100,
    /// % x 100).
    fn read_battery(&mut self) -> Option<Result<BatteryReading, LinkError>> {
        let reply = self.link.transact(
            |b| instruction::read(b, opencr::ID, opencr::BATTERY_VOLTAGE.address, BATTERY_LEN),
            opencr::ID,
            usize::from(BATTERY_LEN),
        );
        Some(reply.map(|r| BatteryReading {
            voltage_v: f64::from(r.i32_at(0)) / 100.0,
            charge_percent: f64::from(r.i32_at(4)) / 100.0,
        }))
    }

    /// Zero velocity, then torque off; both are attempted.
    fn stop(&mut self) -> Result<(), LinkError> {
        let zero = self.write_raw(0, 0);
        let torque = self.write(opencr::MOTOR_TORQUE_ENABLE.address, &[0]);
        zero.and(torque)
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

    type Table = ControlTable<{ opencr::TABLE_LEN }>;

    /// An OpenCR control table answering over a MemTransport; returns the shared table.
    fn board(model: u16) -> (OpenCr<MemTransport>, Rc<RefCell<Table>>) {
        let mut t = match Table::from_items(opencr::ITEMS) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        let ok = t.set_u16(0, model).and(t.set_u8(7, opencr::ID)).and(t.set_i32(128, -10)).and(t.set_i32(140, 4096));
        assert!(ok.is_ok());
        let table = Rc::new(RefCell::new(t));
        let shared = Rc::clone(&table);
        let mut parser: Parser<256> = Parser::new();
        let transport = MemTransport::new(Box::new(move |bytes, _| {
            let mut out = Vec::new();
            let mut table = shared.borrow_mut();
            parser.push_slice(bytes, |p| {
                if let Packet::Instruction(p) = p {
                    let mut buf = [0u8; 256];
                    if let Ok(h) = handle(&p, core::slice::from_mut(&mut *table), &mut buf) {
                        out.extend_from_slice(&buf[..h.reply_len]);
                    }
                }
            });
            out
        }));
        (OpenCr::new(Link::new(transport, Duration::from_millis(5)), DriveLimits::TB3_BURGER), table)
    }

    /// A twist; the wheel speeds are left at zero, so the test shows the twist is used.
    fn drive(v: f64, w: f64) -> Drive {
        Drive { twist: Twist { linear_mps: v, angular_radps: w }, wheels: WheelSpeeds::default() }
    }

    #[test]
    fn connect_checks_the_model_and_enables_torque() {
        let (mut d, table) = board(opencr::MODEL);
        assert!(d.connect(false).is_ok());
        assert_eq!(table.borrow().get_u8(149), Some(1));
        let (mut d, table) = board(0x1234);
        match d.connect(false) {
            Err(ConnectError::WrongModel { found: 0x1234, expected: 0x5000, .. }) => {}
            other => panic!("{other:?}"),
        }
        assert_eq!(table.borrow().get_u8(149), Some(0), "no torque on a wrong device");
    }

    #[test]
    fn commands_heartbeat_readback_and_stop_reach_the_table() {
        let (mut d, table) = board(opencr::MODEL);
        assert!(d.connect(false).is_ok());
        assert!(d.write_command(&drive(0.15, -0.5)).is_ok());
        assert_eq!(table.borrow().get_i32(150), Some(15));
        assert_eq!(table.borrow().get_i32(170), Some(-50));
        assert!(d.service(1_000, false).is_ok());
        assert!(d.service(2_000, true).is_ok(), "not due yet");
        assert_eq!(table.borrow().get_u8(19), Some(1));
        assert!(d.service(1_000 + HEARTBEAT_PERIOD_NS, false).is_ok());
        assert_eq!(table.borrow().get_u8(19), Some(2));
        let r = match d.read_state() {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        };
        assert_eq!((r.left_ticks, r.right_ticks), (0, 4096));
        assert!((r.left_radps - units::velocity_raw_to_radps(-10)).abs() < 1e-12);
        assert!(d.stop().is_ok());
        assert_eq!((table.borrow().get_i32(150), table.borrow().get_i32(170)), (Some(0), Some(0)));
        assert_eq!(table.borrow().get_u8(149), Some(0));
    }

    #[test]
    fn battery_reads_volts_and_percent_from_42_and_46() {
        let (mut d, table) = board(opencr::MODEL);
        {
            let mut t = table.borrow_mut();
            assert!(t.set_i32(42, 1148).and(t.set_i32(46, 8725)).is_ok());
        }
        match d.read_battery() {
            Some(Ok(b)) => assert_eq!(b, BatteryReading { voltage_v: 11.48, charge_percent: 87.25 }),
            other => panic!("{other:?}"),
        }
    }
}
