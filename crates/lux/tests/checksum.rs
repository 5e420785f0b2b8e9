//! The line checksum: XOR of the bytes between `$` and `*`, two hex digits.

use lightseek_lux::checksum::{checksum, checksum_hex, parse_checksum_hex};

#[test]
fn xor_of_body_bytes() {
    assert_eq!(checksum(b""), 0x00);
    assert_eq!(checksum(b"A"), 0x41);
    assert_eq!(checksum(b"AA"), 0x00);
    assert_eq!(checksum(b"LUX,0,181,0.83"), 0x70);
    assert_eq!(checksum(b"LUXBOOT,1.0.0,BH1750,8.33"), 0x55);
    assert_eq!(checksum(b"LUXERR,3,541,2"), 0x19);
}

#[test]
fn hex_is_upper_case_high_nibble_first() {
    assert_eq!(checksum_hex(0x00), *b"00");
    assert_eq!(checksum_hex(0x0A), *b"0A");
    assert_eq!(checksum_hex(0x5A), *b"5A");
    assert_eq!(checksum_hex(0xFF), *b"FF");
}

#[test]
fn hex_parses_either_case_and_refuses_non_hex() {
    assert_eq!(parse_checksum_hex(*b"5A"), Some(0x5A));
    assert_eq!(parse_checksum_hex(*b"5a"), Some(0x5A));
    assert_eq!(parse_checksum_hex(*b"fF"), Some(0xFF));
    assert_eq!(parse_checksum_hex(*b"G0"), None);
    assert_eq!(parse_checksum_hex(*b"0 "), None);
    assert_eq!(parse_checksum_hex(*b"\r\n"), None);
}

#[test]
fn every_byte_round_trips_through_hex() {
    for value in 0..=u8::MAX {
        assert_eq!(parse_checksum_hex(checksum_hex(value)), Some(value));
    }
}
