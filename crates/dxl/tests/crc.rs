//! CRC-16 (poly 0x8005) against the protocol's published packets.

mod common;

use lightseek_dxl::crc::{crc16, crc16_update};

#[test]
fn standard_check_value_of_crc16_umts() {
    // Poly 0x8005, init 0, no reflection, no xorout is the catalogued CRC-16/UMTS.
    assert_eq!(crc16(b"123456789"), 0xFEE8);
}

#[test]
fn empty_input_is_the_initial_value() {
    assert_eq!(crc16(&[]), 0);
}

#[test]
fn published_packets_carry_their_crc_low_byte_first() {
    for packet in common::ALL {
        let (body, crc) = packet.split_at(packet.len() - 2);
        assert_eq!(crc16(body).to_le_bytes(), crc, "packet {packet:02X?}");
    }
    assert_eq!(crc16(&common::PING[..8]), 0x4E19);
    assert_eq!(crc16(&common::SYNC_WRITE[..22]), 0x8782);
}

#[test]
fn incremental_update_equals_one_shot() {
    let data = common::SYNC_WRITE;
    for split in 0..data.len() {
        let (a, b) = data.split_at(split);
        assert_eq!(crc16_update(crc16(a), b), crc16(data));
    }
}

#[test]
fn agrees_with_dynamixel2_checksum() {
    let mut data = [0u8; 300];
    for (i, b) in data.iter_mut().enumerate() {
        *b = (i * 37 + 11) as u8;
    }
    for len in [0, 1, 2, 7, 64, 255, 300] {
        assert_eq!(crc16(&data[..len]), dynamixel2::checksum::calculate_checksum(0, &data[..len]));
    }
}
