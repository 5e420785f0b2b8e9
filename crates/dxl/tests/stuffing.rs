//! Byte stuffing `FF FF FD` -> `FF FF FD FD` and back.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use lightseek_dxl::EncodeError;
use lightseek_dxl::stuffing::{stuff, stuffed_len, unstuff_in_place};

fn stuffed(raw: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; raw.len() * 2 + 1];
    let n = stuff(raw, &mut out).expect("buffer is large enough");
    assert_eq!(n, stuffed_len(raw));
    out.truncate(n);
    out
}

fn unstuffed(data: &[u8]) -> Vec<u8> {
    let mut buf = data.to_vec();
    let n = unstuff_in_place(&mut buf);
    buf.truncate(n);
    buf
}

#[test]
fn header_pattern_gets_an_extra_fd() {
    assert_eq!(stuffed(&[0xFF, 0xFF, 0xFD]), [0xFF, 0xFF, 0xFD, 0xFD]);
    assert_eq!(stuffed(&[0x01, 0xFF, 0xFF, 0xFD, 0x00]), [0x01, 0xFF, 0xFF, 0xFD, 0xFD, 0x00]);
}

#[test]
fn robotis_forum_example_with_leading_ff_run() {
    // Writing FF FF FF FF FD 01: the pattern is the last two FFs and the FD.
    assert_eq!(stuffed(&[0xFF, 0xFF, 0xFF, 0xFF, 0xFD, 0x01]), [0xFF, 0xFF, 0xFF, 0xFF, 0xFD, 0xFD, 0x01]);
}

#[test]
fn already_stuffed_looking_data_gets_stuffed_again() {
    assert_eq!(stuffed(&[0xFF, 0xFF, 0xFD, 0xFD]), [0xFF, 0xFF, 0xFD, 0xFD, 0xFD]);
}

#[test]
fn repeated_patterns_each_get_one_fd() {
    let raw = [0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD];
    assert_eq!(stuffed(&raw), [0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFD, 0xFD]);
}

#[test]
fn near_misses_are_untouched() {
    for raw in [&[0xFF, 0xFD, 0xFD][..], &[0xFF, 0xFE, 0xFD], &[0xFF, 0xFF, 0xFC], &[0xFD, 0xFF, 0xFF]] {
        assert_eq!(stuffed(raw), raw);
        assert_eq!(unstuffed(raw), raw);
    }
}

#[test]
fn round_trips() {
    let cases: [&[u8]; 6] = [
        &[],
        &[0xFF, 0xFF, 0xFD],
        &[0xFF, 0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFD, 0x00],
        &[0x12, 0xFF, 0xFF, 0xFD, 0x00, 0x34],
        &[0xFF; 9],
        &[0xFD; 9],
    ];
    for raw in cases {
        assert_eq!(unstuffed(&stuffed(raw)), raw, "raw {raw:02X?}");
    }
}

#[test]
fn unstuffing_drops_only_the_fd_after_a_pattern() {
    assert_eq!(unstuffed(&[0xFF, 0xFF, 0xFD, 0xFD, 0xFD]), [0xFF, 0xFF, 0xFD, 0xFD]);
    // Not produced by a correct sender: kept as is.
    assert_eq!(unstuffed(&[0xFF, 0xFF, 0xFD, 0x00]), [0xFF, 0xFF, 0xFD, 0x00]);
}

#[test]
fn too_small_output_is_an_error() {
    let mut out = [0u8; 3];
    assert_eq!(stuff(&[0xFF, 0xFF, 0xFD], &mut out), Err(EncodeError::BufferTooSmall { capacity: 3 }));
    let mut out = [0u8; 4];
    assert_eq!(stuff(&[0xFF, 0xFF, 0xFD], &mut out), Ok(4));
}
