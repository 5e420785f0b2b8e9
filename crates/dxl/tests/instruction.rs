//! Typed instruction encoders and parameter decoders against the published packets.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use lightseek_dxl::EncodeError;
use lightseek_dxl::instruction::{
    FactoryResetMode, ParamsError, PingReply, ReadParams, SyncReadParams, SyncWriteParams, WriteParams, factory_reset,
    ping, read, reboot, sync_read, sync_write, write,
};
use lightseek_dxl::packet::StatusError;

fn bytes(f: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>) -> Vec<u8> {
    let mut buf = [0u8; 64];
    let n = f(&mut buf).expect("encodes");
    buf[..n].to_vec()
}

#[test]
fn typed_encoders_reproduce_published_packets() {
    assert_eq!(bytes(|b| ping(b, 1)), common::PING);
    assert_eq!(bytes(|b| read(b, 1, 132, 4)), common::READ);
    assert_eq!(bytes(|b| write(b, 1, 116, &512u32.to_le_bytes())), common::WRITE);
    assert_eq!(bytes(|b| sync_read(b, 132, 4, &[1, 2])), common::SYNC_READ);
    let one = 150u32.to_le_bytes();
    let two = 170u32.to_le_bytes();
    assert_eq!(bytes(|b| sync_write(b, 116, 4, [(1, &one[..]), (2, &two[..])])), common::SYNC_WRITE);
    assert_eq!(bytes(|b| reboot(b, 1)), common::REBOOT);
    assert_eq!(bytes(|b| factory_reset(b, 1, FactoryResetMode::ExceptId)), common::FACTORY_RESET);
}

#[test]
fn ping_reply_encodes_and_parses() {
    let reply = PingReply { model_number: 0x0406, firmware_version: 0x26 };
    assert_eq!(bytes(|b| reply.encode(b, 1, StatusError::NONE)), common::PING_STATUS);
    assert_eq!(PingReply::parse(&[0x06, 0x04, 0x26]), Ok(reply));
    assert_eq!(PingReply::parse(&[0x06, 0x04]), Err(ParamsError::Length { expected: 3, actual: 2 }));
}

#[test]
fn encoders_refuse_bad_ids_and_lengths() {
    let mut buf = [0u8; 64];
    assert_eq!(read(&mut buf, 0xFE, 0, 2), Err(EncodeError::InvalidId(0xFE)));
    assert_eq!(sync_read(&mut buf, 132, 4, &[1, 0xFE]), Err(EncodeError::InvalidId(0xFE)));
    let short = [0u8; 3];
    assert_eq!(
        sync_write(&mut buf, 104, 4, [(1, &short[..])]),
        Err(EncodeError::DataLengthMismatch { expected: 4, actual: 3 })
    );
    assert_eq!(FactoryResetMode::All.byte(), 0xFF);
    assert_eq!(FactoryResetMode::ExceptIdAndBaud.byte(), 0x02);
}

#[test]
fn read_params() {
    assert_eq!(ReadParams::parse(&[0x84, 0x00, 0x04, 0x00]), Ok(ReadParams { address: 132, length: 4 }));
    assert_eq!(ReadParams::parse(&[0x0A, 0x00, 0xAC, 0x00]), Ok(ReadParams { address: 10, length: 172 }));
    assert_eq!(ReadParams::parse(&[0x84, 0x00, 0x04]), Err(ParamsError::Length { expected: 4, actual: 3 }));
    assert_eq!(ReadParams::parse(&[0; 5]), Err(ParamsError::Length { expected: 4, actual: 5 }));
}

#[test]
fn write_params() {
    let params = [0x96, 0x00, 1, 2, 3];
    assert_eq!(WriteParams::parse(&params), Ok(WriteParams { address: 150, data: &[1, 2, 3] }));
    assert_eq!(WriteParams::parse(&[0x13, 0x00]), Ok(WriteParams { address: 19, data: &[] }));
    assert_eq!(WriteParams::parse(&[0x13]), Err(ParamsError::Length { expected: 2, actual: 1 }));
}

#[test]
fn sync_read_params() {
    let params = [0x84, 0x00, 0x04, 0x00, 0x01, 0x02];
    assert_eq!(SyncReadParams::parse(&params), Ok(SyncReadParams { address: 132, length: 4, ids: &[1, 2] }));
    assert_eq!(SyncReadParams::parse(&params[..4]).map(|p| p.ids.len()), Ok(0));
    assert_eq!(SyncReadParams::parse(&params[..3]), Err(ParamsError::Length { expected: 4, actual: 3 }));
}

#[test]
fn sync_write_params_iterate_entries() {
    let params = [0x74, 0x00, 0x04, 0x00, 0x01, 0x96, 0x00, 0x00, 0x00, 0x02, 0xAA, 0x00, 0x00, 0x00];
    let sync = SyncWriteParams::parse(&params).expect("valid");
    assert_eq!((sync.address, sync.length), (116, 4));
    let entries: Vec<(u8, &[u8])> = sync.entries().collect();
    assert_eq!(entries, [(1, &[0x96, 0, 0, 0][..]), (2, &[0xAA, 0, 0, 0][..])]);
    assert_eq!(sync.entries().len(), 2);

    assert_eq!(SyncWriteParams::parse(&params[..13]), Err(ParamsError::SyncWriteLayout));
    assert_eq!(SyncWriteParams::parse(&[0x74, 0x00, 0x00, 0x00, 0x01]), Err(ParamsError::SyncWriteLayout));
    assert_eq!(SyncWriteParams::parse(&[0x74]), Err(ParamsError::Length { expected: 4, actual: 1 }));
    assert_eq!(SyncWriteParams::parse(&params[..4]).map(|s| s.entries().count()), Ok(0));
}
