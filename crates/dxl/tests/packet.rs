//! Frame encoding and one-shot decoding: layout, length, CRC, ids.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use lightseek_dxl::packet::{
    DecodeError, EncodeError, Instruction, InstructionPacket, MIN_FRAME_LEN, Packet, PacketWriter, StatusError,
    StatusPacket, decode_frame, encode_instruction, encode_status,
};
use lightseek_dxl::{BROADCAST_ID, DeviceError};

fn decode(frame: &[u8]) -> Result<Packet<'static>, DecodeError> {
    let frame: &'static mut [u8] = Box::leak(frame.to_vec().into_boxed_slice());
    decode_frame(frame)
}

fn instruction(frame: &[u8]) -> InstructionPacket<'static> {
    match decode(frame) {
        Ok(Packet::Instruction(p)) => p,
        other => panic!("expected an instruction, got {other:?}"),
    }
}

fn status(frame: &[u8]) -> StatusPacket<'static> {
    match decode(frame) {
        Ok(Packet::Status(p)) => p,
        other => panic!("expected a status, got {other:?}"),
    }
}

fn encoded_instruction(id: u8, ins: Instruction, params: &[u8]) -> Vec<u8> {
    let mut buf = [0u8; 64];
    let n = encode_instruction(&mut buf, id, ins, params).expect("fits");
    buf[..n].to_vec()
}

#[test]
fn ping_vector_encodes_and_decodes() {
    assert_eq!(encoded_instruction(1, Instruction::PING, &[]), common::PING);
    let p = instruction(common::PING);
    assert_eq!((p.id, p.instruction, p.params), (1, Instruction::PING, &[][..]));
}

#[test]
fn ping_status_vector_encodes_and_decodes() {
    let mut buf = [0u8; 32];
    let n = encode_status(&mut buf, 1, StatusError::NONE, &[0x06, 0x04, 0x26]).expect("fits");
    assert_eq!(&buf[..n], common::PING_STATUS);
    let s = status(common::PING_STATUS);
    assert_eq!((s.id, s.error, s.params), (1, StatusError::NONE, &[0x06, 0x04, 0x26][..]));
}

#[test]
fn read_sync_read_sync_write_vectors_round_trip() {
    for frame in [common::READ, common::SYNC_READ, common::SYNC_WRITE, common::WRITE, common::REBOOT] {
        let p = instruction(frame);
        let mut buf = [0u8; 64];
        let n = p.encode(&mut buf).expect("fits");
        assert_eq!(&buf[..n], frame);
    }
    let p = instruction(common::SYNC_WRITE);
    assert_eq!(p.id, BROADCAST_ID);
    assert_eq!(p.instruction, Instruction::SYNC_WRITE);
    assert_eq!(p.params, [0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00, 0x00, 0x02, 0xAA, 0x00, 0x00, 0x00]);
}

#[test]
fn status_vectors_round_trip() {
    for frame in [common::WRITE_STATUS, common::READ_STATUS, common::SYNC_READ_STATUS_2] {
        let s = status(frame);
        let mut buf = [0u8; 64];
        let n = s.encode(&mut buf).expect("fits");
        assert_eq!(&buf[..n], frame);
    }
    assert_eq!(status(common::READ_STATUS).params, 166i32.to_le_bytes());
    assert_eq!(status(common::SYNC_READ_STATUS_2).params, 2079i32.to_le_bytes());
}

#[test]
fn stuffed_params_change_length_and_are_restored_on_decode() {
    let params = [0xFF, 0xFF, 0xFD, 0x00, 0xFF, 0xFF, 0xFD];
    let frame = encoded_instruction(3, Instruction::WRITE, &params);
    // Two stuffing bytes: LEN = 1 instruction + 9 stuffed params + 2 CRC.
    assert_eq!(frame[5..7], [12, 0]);
    assert_eq!(frame[8..17], [0xFF, 0xFF, 0xFD, 0xFD, 0x00, 0xFF, 0xFF, 0xFD, 0xFD]);
    let p = instruction(&frame);
    assert_eq!(p.params, params);
}

#[test]
fn status_error_byte_takes_part_in_stuffing() {
    // Error byte FF (alert + number 127) followed by FF FD: the FD gets stuffed.
    let mut buf = [0u8; 32];
    let n = encode_status(&mut buf, 5, StatusError::from_byte(0xFF), &[0xFF, 0xFD, 0x07]).expect("fits");
    assert_eq!(buf[8..13], [0xFF, 0xFF, 0xFD, 0xFD, 0x07]);
    let s = status(&buf[..n]);
    assert_eq!(s.error.byte(), 0xFF);
    assert_eq!(s.params, [0xFF, 0xFD, 0x07]);
}

#[test]
fn status_error_flags() {
    let e = StatusError::from_byte(0x87);
    assert!(e.alert());
    assert_eq!(e.error(), Some(DeviceError::Access));
    let e = StatusError::new(false, Some(DeviceError::DataRange));
    assert_eq!(e.byte(), 0x04);
    assert!(!e.alert());
    assert_eq!(StatusError::new(true, None).byte(), 0x80);
    assert_eq!(StatusError::new(true, None).error(), None);
    let numbers: Vec<u8> = [
        DeviceError::ResultFail,
        DeviceError::Instruction,
        DeviceError::Crc,
        DeviceError::DataRange,
        DeviceError::DataLength,
        DeviceError::DataLimit,
        DeviceError::Access,
    ]
    .iter()
    .map(|e| e.number())
    .collect();
    assert_eq!(numbers, [1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(DeviceError::from_number(0x0A), Some(DeviceError::Other(10)));
}

#[test]
fn invalid_ids_are_refused() {
    let mut buf = [0u8; 32];
    for id in [253, 255] {
        assert_eq!(encode_instruction(&mut buf, id, Instruction::PING, &[]), Err(EncodeError::InvalidId(id)));
    }
    assert_eq!(encode_status(&mut buf, BROADCAST_ID, StatusError::NONE, &[]), Err(EncodeError::InvalidId(0xFE)));
    assert_eq!(encode_instruction(&mut buf, BROADCAST_ID, Instruction::PING, &[]), Ok(10));
    assert_eq!(encode_instruction(&mut buf, 252, Instruction::PING, &[]), Ok(10));
}

#[test]
fn too_small_buffers_are_refused() {
    let mut buf = [0u8; MIN_FRAME_LEN - 1];
    assert_eq!(
        encode_instruction(&mut buf, 1, Instruction::PING, &[]),
        Err(EncodeError::BufferTooSmall { capacity: 9 })
    );
    let mut buf = [0u8; 13];
    // Read needs 14 bytes.
    assert_eq!(
        encode_instruction(&mut buf, 1, Instruction::READ, &[0x84, 0, 4, 0]),
        Err(EncodeError::BufferTooSmall { capacity: 13 })
    );
    let mut buf = [0u8; 14];
    assert_eq!(encode_instruction(&mut buf, 1, Instruction::READ, &[0x84, 0, 4, 0]), Ok(14));
}

#[test]
fn length_field_overflow_is_too_many_params() {
    let params = vec![0u8; 65_533];
    let mut buf = vec![0u8; 70_000];
    // 1 instruction + 65533 params + 2 CRC = 65536 > u16::MAX.
    assert_eq!(encode_instruction(&mut buf, 1, Instruction::WRITE, &params), Err(EncodeError::TooManyParams));
    assert_eq!(encode_instruction(&mut buf, 1, Instruction::WRITE, &params[1..]), Ok(7 + 65_535));
}

#[test]
fn packet_writer_builds_multi_part_params() {
    let mut buf = [0u8; 32];
    let mut w = PacketWriter::instruction(&mut buf, 1, Instruction::WRITE).expect("fits");
    w.push(&116u16.to_le_bytes()).expect("fits");
    w.push(&512u32.to_le_bytes()).expect("fits");
    let n = w.finish().expect("fits");
    assert_eq!(&buf[..n], common::WRITE);
}

#[test]
fn decode_rejects_corruption() {
    let mut bad_crc = common::PING.to_vec();
    bad_crc[9] ^= 0x01;
    assert_eq!(decode(&bad_crc), Err(DecodeError::BadCrc { received: 0x4F19, computed: 0x4E19 }));

    let mut bad_header = common::PING.to_vec();
    bad_header[3] = 0x01;
    assert_eq!(decode(&bad_header), Err(DecodeError::BadHeader));

    assert_eq!(decode(&common::PING[..9]), Err(DecodeError::BadLength { frame_len: 9 }));
    let mut long = common::PING.to_vec();
    long.push(0);
    assert_eq!(decode(&long), Err(DecodeError::BadLength { frame_len: 11 }));

    // A status packet from the broadcast id.
    let mut buf = [0u8; 32];
    let n = encode_instruction(&mut buf, BROADCAST_ID, Instruction::STATUS, &[0]).expect("fits");
    assert_eq!(decode(&buf[..n]), Err(DecodeError::InvalidId(0xFE)));
    // A status packet without error byte.
    let n = encode_instruction(&mut buf, 1, Instruction::STATUS, &[]).expect("fits");
    assert_eq!(decode(&buf[..n]), Err(DecodeError::MissingErrorByte));
}

#[test]
fn unknown_instructions_still_decode() {
    let frame = encoded_instruction(9, Instruction(0x77), &[1, 2]);
    let p = instruction(&frame);
    assert_eq!(p.instruction, Instruction(0x77));
    assert_eq!(p.instruction.name(), None);
    assert_eq!(format!("{:?}", p.instruction), "Instruction(0x77)");
    assert_eq!(format!("{:?}", Instruction::SYNC_READ), "SyncRead");
}
