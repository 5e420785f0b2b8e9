//! The device side: control table access rights and the generic responder.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use lightseek_dxl::device::{TableError, WrittenRange};
use lightseek_dxl::instruction::{PingReply, ping, read, reboot, sync_read, sync_write, write};
use lightseek_dxl::packet::{EncodeError, Instruction, InstructionPacket, Packet, StatusError, encode_instruction};
use lightseek_dxl::table::{Access, Item, opencr, xl430};
use lightseek_dxl::{ControlTable, Device, DeviceError, Handled, Parser, handle};

type Table = ControlTable<{ xl430::TABLE_LEN }>;

fn xl430_table(id: u8) -> Table {
    let mut t = Table::from_items(xl430::ITEMS).expect("layout fits");
    t.set_u16(xl430::MODEL_NUMBER.address, xl430::MODEL).expect("in range");
    t.set_u8(xl430::FIRMWARE_VERSION.address, 45).expect("in range");
    t.set_u8(xl430::ID_ITEM.address, id).expect("in range");
    t
}

fn wheels() -> [Table; 2] {
    [xl430_table(xl430::LEFT_ID), xl430_table(xl430::RIGHT_ID)]
}

/// Status packets in `bytes`, as (id, error byte, params).
fn statuses(bytes: &[u8]) -> Vec<(u8, StatusError, Vec<u8>)> {
    let mut parser: Parser = Parser::new();
    let mut out = Vec::new();
    parser.push_slice(bytes, |p| match p {
        Packet::Status(s) => out.push((s.id, s.error, s.params.to_vec())),
        Packet::Instruction(i) => panic!("device sent an instruction {i:?}"),
    });
    assert_eq!(parser.stats().garbage_bytes, 0, "replies must be clean frames");
    out
}

/// Encodes with `encode`, decodes, and hands the instruction packet to `handle`; returns
/// what it did and the raw reply bytes.
fn run_raw<D: Device>(
    devices: &mut [D],
    encode: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>,
) -> (Handled, Vec<u8>) {
    let mut frame = [0u8; 300];
    let n = encode(&mut frame).expect("encodes");
    let mut parser: Parser = Parser::new();
    let mut decoded = None;
    parser.push_slice(&frame[..n], |p| {
        if let Packet::Instruction(p) = p {
            decoded = Some((p.id, p.instruction, p.params.to_vec()));
        }
    });
    let (id, instruction, params) = decoded.expect("one instruction");
    let packet = InstructionPacket { id, instruction, params: &params };
    let mut out = [0u8; 600];
    let handled = handle(&packet, devices, &mut out).expect("replies fit");
    (handled, out[..handled.reply_len].to_vec())
}

/// As [`run_raw`], with the replies decoded.
fn run<D: Device>(
    devices: &mut [D],
    encode: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>,
) -> (Handled, Vec<(u8, StatusError, Vec<u8>)>) {
    let (handled, raw) = run_raw(devices, encode);
    (handled, statuses(&raw))
}

const OK: StatusError = StatusError::NONE;

#[test]
fn ping_answers_model_and_firmware() {
    let mut devs = wheels();
    let (handled, replies) = run(&mut devs, |b| ping(b, 2));
    assert_eq!(handled.replies, 1);
    assert_eq!(handled.written, None);
    assert_eq!(replies, [(2, OK, vec![0x24, 0x04, 45])]);
    assert_eq!(PingReply::parse(&replies[0].2), Ok(PingReply { model_number: 1060, firmware_version: 45 }));
}

#[test]
fn nobody_answers_for_an_unserved_id() {
    let mut devs = wheels();
    for encode in [ping as fn(&mut [u8], u8) -> Result<usize, EncodeError>, reboot] {
        let (handled, replies) = run(&mut devs, |b| encode(b, 3));
        assert_eq!((handled.reply_len, replies.len()), (0, 0));
    }
}

#[test]
fn broadcast_ping_gets_every_device() {
    let mut devs = wheels();
    let (handled, replies) = run(&mut devs, |b| ping(b, 0xFE));
    assert_eq!(handled.replies, 2);
    assert_eq!(replies.iter().map(|r| r.0).collect::<Vec<_>>(), [1, 2]);
}

#[test]
fn read_returns_table_bytes() {
    let mut devs = wheels();
    devs[0].set_i32(xl430::PRESENT_POSITION.address, -123_456).expect("in range");
    let (_, replies) = run(&mut devs, |b| read(b, 1, 132, 4));
    assert_eq!(replies, [(1, OK, (-123_456i32).to_le_bytes().to_vec())]);
}

#[test]
fn read_reply_is_stuffed_when_data_looks_like_a_header() {
    let mut devs = wheels();
    devs[0].set(xl430::PRESENT_POSITION.address, &[0xFF, 0xFF, 0xFD, 0x00]).expect("in range");
    let (handled, raw) = run_raw(&mut devs, |b| read(b, 1, 132, 4));
    // 11 bytes of framing + 4 data + 1 stuffing byte.
    assert_eq!(handled.reply_len, 16);
    assert_eq!(raw[9..14], [0xFF, 0xFF, 0xFD, 0xFD, 0x00]);
    assert_eq!(statuses(&raw), [(1, OK, vec![0xFF, 0xFF, 0xFD, 0x00])]);
}

#[test]
fn read_errors() {
    let mut devs = wheels();
    let (_, replies) = run(&mut devs, |b| read(b, 1, 250, 10));
    assert_eq!(replies, [(1, DeviceError::DataRange.into(), vec![])]);
    let (_, replies) = run(&mut devs, |b| encode_instruction(b, 2, Instruction::READ, &[132, 0, 4]));
    assert_eq!(replies, [(2, DeviceError::DataLength.into(), vec![])]);
    // A broadcast Read is not answered.
    let (handled, _) = run(&mut devs, |b| encode_instruction(b, 0xFE, Instruction::READ, &[132, 0, 4, 0]));
    assert_eq!(handled.reply_len, 0);
}

#[test]
fn write_applies_and_reports_the_range() {
    let mut devs = wheels();
    let (handled, replies) = run(&mut devs, |b| write(b, 2, 104, &(-200i32).to_le_bytes()));
    assert_eq!(replies, [(2, OK, vec![])]);
    assert_eq!(handled.written, Some(WrittenRange { address: 104, len: 4 }));
    assert_eq!(devs[1].get_i32(xl430::GOAL_VELOCITY.address), Some(-200));
    assert_eq!(devs[0].get_i32(xl430::GOAL_VELOCITY.address), Some(0));
}

#[test]
fn write_to_read_only_is_an_access_error_and_changes_nothing() {
    let mut devs = wheels();
    // Goal velocity (RW) and the start of present velocity (R) in one write: all or nothing.
    let (handled, replies) = run(&mut devs, |b| write(b, 1, 126, &[1, 2, 3, 4]));
    assert_eq!(replies, [(1, DeviceError::Access.into(), vec![])]);
    assert_eq!(handled.written, None);
    assert_eq!(devs[0].get(126, 4), Some(&[0u8; 4][..]));
    // Reserved bytes are not writable either.
    let (_, replies) = run(&mut devs, |b| write(b, 1, 14, &[1]));
    assert_eq!(replies[0].1.error(), Some(DeviceError::Access));
}

#[test]
fn write_past_the_table_is_a_range_error() {
    let mut devs = wheels();
    let (_, replies) = run(&mut devs, |b| write(b, 1, 254, &[1, 2, 3]));
    assert_eq!(replies, [(1, DeviceError::DataRange.into(), vec![])]);
    let (_, replies) = run(&mut devs, |b| encode_instruction(b, 1, Instruction::WRITE, &[64]));
    assert_eq!(replies, [(1, DeviceError::DataLength.into(), vec![])]);
}

#[test]
fn broadcast_write_applies_everywhere_silently() {
    let mut devs = wheels();
    let (handled, replies) = run(&mut devs, |b| write(b, 0xFE, 64, &[1]));
    assert!(replies.is_empty());
    assert_eq!(handled.written, Some(WrittenRange { address: 64, len: 1 }));
    assert_eq!(devs.iter().map(|d| d.get_u8(64)).collect::<Vec<_>>(), [Some(1), Some(1)]);
}

#[test]
fn sync_read_answers_in_list_order_for_served_ids() {
    let mut devs = wheels();
    devs[0].set_i32(132, 1111).expect("in range");
    devs[1].set_i32(132, -2222).expect("in range");
    let (handled, replies) = run(&mut devs, |b| sync_read(b, 132, 4, &[2, 9, 1]));
    assert_eq!(handled.replies, 2);
    assert_eq!(replies, [(2, OK, (-2222i32).to_le_bytes().to_vec()), (1, OK, 1111i32.to_le_bytes().to_vec())]);
    // Sync Read must be broadcast; addressed to one id it is ignored.
    let (handled, _) = run(&mut devs, |b| encode_instruction(b, 1, Instruction::SYNC_READ, &[132, 0, 4, 0, 1]));
    assert_eq!(handled.reply_len, 0);
}

#[test]
fn sync_write_applies_per_id_silently() {
    let mut devs = wheels();
    let left = 100i32.to_le_bytes();
    let right = (-100i32).to_le_bytes();
    let (handled, replies) =
        run(&mut devs, |b| sync_write(b, 104, 4, [(1, &left[..]), (2, &right[..]), (7, &left[..])]));
    assert!(replies.is_empty());
    assert_eq!(handled.written, Some(WrittenRange { address: 104, len: 4 }));
    assert_eq!(devs[0].get_i32(104), Some(100));
    assert_eq!(devs[1].get_i32(104), Some(-100));

    // An entry hitting read-only bytes is dropped, the others still apply.
    let (handled, _) = run(&mut devs, |b| sync_write(b, 128, 4, [(1, &left[..])]));
    assert_eq!(handled.written, None);
    assert_eq!(devs[0].get_i32(128), Some(0));
}

#[test]
fn unsupported_instructions_get_an_instruction_error_unless_broadcast() {
    let mut devs = wheels();
    let (_, replies) = run(&mut devs, |b| reboot(b, 1));
    assert_eq!(replies, [(1, DeviceError::Instruction.into(), vec![])]);
    let (handled, _) = run(&mut devs, |b| reboot(b, 0xFE));
    assert_eq!(handled.reply_len, 0);
    let (_, replies) = run(&mut devs, |b| encode_instruction(b, 2, Instruction(0x77), &[]));
    assert_eq!(replies[0].1.error(), Some(DeviceError::Instruction));
}

/// The OpenCR answers Ping/Read/Write only and raises the alert bit when told to.
struct FakeOpenCr {
    table: ControlTable<{ opencr::TABLE_LEN }>,
    alert: bool,
    writes: Vec<(u16, Vec<u8>)>,
}

impl Device for FakeOpenCr {
    fn id(&self) -> u8 {
        opencr::ID
    }
    fn ping_reply(&self) -> PingReply {
        PingReply { model_number: opencr::MODEL, firmware_version: 1 }
    }
    fn read(&mut self, address: u16, out: &mut [u8]) -> Result<(), DeviceError> {
        self.table.bus_read(address, out)
    }
    fn write(&mut self, address: u16, data: &[u8]) -> Result<(), DeviceError> {
        self.table.bus_write(address, data)?;
        self.writes.push((address, data.to_vec()));
        Ok(())
    }
    fn supports(&self, instruction: Instruction) -> bool {
        matches!(instruction, Instruction::PING | Instruction::READ | Instruction::WRITE)
    }
    fn alert(&self) -> bool {
        self.alert
    }
}

fn fake_opencr() -> FakeOpenCr {
    let mut table = ControlTable::from_items(opencr::ITEMS).expect("layout fits");
    table.set_u16(0, opencr::MODEL).expect("in range");
    table.set_u8(7, opencr::ID).expect("in range");
    FakeOpenCr { table, alert: false, writes: Vec::new() }
}

#[test]
fn opencr_poll_block_spans_reserved_gaps() {
    let mut board = fake_opencr();
    board.table.set_u32(opencr::MILLIS.address, 123_456).expect("in range");
    board.table.set_i32(opencr::PRESENT_POSITION_RIGHT.address, -42).expect("in range");
    let mut devs = [&mut board];
    let (_, replies) = run(&mut devs, |b| read(b, 200, opencr::POLL_ADDRESS, opencr::POLL_LEN));
    let (id, error, data) = &replies[0];
    assert_eq!((*id, *error, data.len()), (200, OK, 172));
    assert_eq!(data[..4], 123_456u32.to_le_bytes());
    assert_eq!(data[130..134], (-42i32).to_le_bytes());
}

#[test]
fn opencr_velocity_command_write_is_seen_by_the_emulator() {
    let mut board = fake_opencr();
    let payload = lightseek_dxl::units::opencr_velocity_command(0.1, 0.5).expect("finite");
    let mut devs = [&mut board];
    let (handled, replies) = run(&mut devs, |b| write(b, 200, 150, &payload));
    assert_eq!(replies, [(200, OK, vec![])]);
    assert_eq!(handled.written, Some(WrittenRange { address: 150, len: 24 }));
    assert_eq!(board.writes, [(150, payload.to_vec())]);
    assert_eq!(board.table.get_i32(170), Some(50));
}

#[test]
fn opencr_ignores_sync_instructions_and_reports_alert() {
    let mut board = fake_opencr();
    board.alert = true;
    let mut devs = [&mut board];
    let (handled, _) = run(&mut devs, |b| sync_read(b, 136, 8, &[200]));
    assert_eq!(handled.reply_len, 0);
    let (_, replies) = run(&mut devs, |b| write(b, 200, 0, &[1, 2]));
    assert_eq!(replies[0].1, StatusError::new(true, Some(DeviceError::Access)));
    let (_, replies) = run(&mut devs, |b| ping(b, 200));
    assert!(replies[0].1.alert());
    assert_eq!(replies[0].1.error(), None);
}

#[test]
fn too_small_reply_buffer_is_an_error_but_device_errors_still_fit() {
    let mut devs = wheels();
    let params = [132u8, 0, 100, 0];
    let packet = InstructionPacket { id: 1, instruction: Instruction::READ, params: &params };
    let mut out = [0u8; 40];
    assert_eq!(handle(&packet, &mut devs, &mut out), Err(EncodeError::BufferTooSmall { capacity: 40 }));
    // Out of the table: the error status fits even though the data would not.
    let params = [200u8, 0, 100, 0];
    let packet = InstructionPacket { id: 1, instruction: Instruction::READ, params: &params };
    let handled = handle(&packet, &mut devs, &mut out).expect("error status fits");
    assert_eq!(statuses(&out[..handled.reply_len]), [(1, DeviceError::DataRange.into(), vec![])]);
}

#[test]
fn control_table_construction_and_device_side_access() {
    let bad = [Item { name: "too_far", address: 250, size: 8, access: Access::Read }];
    assert_eq!(
        ControlTable::<256>::from_items(&bad).err(),
        Some(TableError::OutOfRange { address: 250, len: 8, capacity: 256 })
    );
    let mut t = xl430_table(1);
    assert_eq!(t.access(132), Some(Access::Read));
    assert_eq!(t.access(14), Some(Access::Reserved));
    assert_eq!(t.access(256), None);
    // The device itself may write read-only items.
    t.set_u32(128, 0xDEAD_BEEF).expect("in range");
    assert_eq!(t.get_u32(128), Some(0xDEAD_BEEF));
    assert_eq!(t.get_u16(128), Some(0xBEEF));
    assert_eq!(t.get_u32(254), None);
    assert_eq!(t.set_u32(254, 1), Err(TableError::OutOfRange { address: 254, len: 4, capacity: 256 }));
    assert_eq!(t.bytes()[7], 1);
    assert_eq!(Device::id(&t), 1);
}
