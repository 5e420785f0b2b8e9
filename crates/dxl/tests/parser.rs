//! The incremental stream parser: split frames, garbage, resynchronisation, stuffing.

mod common;

use lightseek_dxl::instruction::write;
use lightseek_dxl::packet::{Instruction, Packet};
use lightseek_dxl::{Parser, ParserStats};

/// Owned copy of a delivered packet, so tests can collect several.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Got {
    Instruction { id: u8, instruction: Instruction, params: Vec<u8> },
    Status { id: u8, error: u8, params: Vec<u8> },
}

fn own(p: Packet<'_>) -> Got {
    match p {
        Packet::Instruction(p) => Got::Instruction { id: p.id, instruction: p.instruction, params: p.params.to_vec() },
        Packet::Status(p) => Got::Status { id: p.id, error: p.error.byte(), params: p.params.to_vec() },
    }
}

fn feed<const N: usize>(parser: &mut Parser<N>, bytes: &[u8]) -> Vec<Got> {
    let mut got = Vec::new();
    parser.push_slice(bytes, |p| got.push(own(p)));
    got
}

fn feed_bytewise<const N: usize>(parser: &mut Parser<N>, bytes: &[u8]) -> Vec<Got> {
    let mut got = Vec::new();
    for &b in bytes {
        if let Some(p) = parser.push(b) {
            got.push(own(p));
        }
    }
    while let Some(p) = parser.poll() {
        got.push(own(p));
    }
    got
}

fn ping1() -> Got {
    Got::Instruction { id: 1, instruction: Instruction::PING, params: vec![] }
}

fn read1() -> Got {
    Got::Instruction { id: 1, instruction: Instruction::READ, params: vec![0x84, 0x00, 0x04, 0x00] }
}

fn sync_read12() -> Got {
    Got::Instruction { id: 0xFE, instruction: Instruction::SYNC_READ, params: vec![0x84, 0x00, 0x04, 0x00, 0x01, 0x02] }
}

fn concat(parts: &[&[u8]]) -> Vec<u8> {
    parts.concat()
}

#[test]
fn byte_by_byte_delivers_exactly_at_the_last_byte() {
    let mut parser: Parser = Parser::new();
    let (last, head) = common::PING_STATUS.split_last().expect("non-empty");
    for &b in head {
        assert!(parser.push(b).is_none());
    }
    let got = parser.push(*last).map(own);
    assert_eq!(got, Some(Got::Status { id: 1, error: 0, params: vec![0x06, 0x04, 0x26] }));
    assert_eq!(parser.stats(), ParserStats { packets: 1, packet_bytes: 14, ..ParserStats::default() });
    assert_eq!(parser.buffered(), 0);
}

#[test]
fn two_packets_in_one_slice() {
    let mut parser: Parser = Parser::new();
    let got = feed(&mut parser, &concat(&[common::PING, common::READ]));
    assert_eq!(got, [ping1(), read1()]);
    assert_eq!(parser.stats().packets, 2);
    assert_eq!(parser.stats().garbage_bytes, 0);
}

#[test]
fn every_split_point_gives_the_same_packets() {
    let stream = concat(&[common::SYNC_WRITE, common::PING, common::READ_STATUS]);
    for split in 0..=stream.len() {
        let mut parser: Parser<64> = Parser::new();
        let mut got = feed(&mut parser, &stream[..split]);
        got.extend(feed(&mut parser, &stream[split..]));
        assert_eq!(got.len(), 3, "split at {split}");
        assert_eq!(got[1], ping1());
    }
}

#[test]
fn leading_and_interleaved_garbage_is_skipped_and_counted() {
    let stream = concat(&[&[0x00, 0x13, 0xFD, 0x42], common::PING, &[0xAA; 5], common::READ]);
    let mut parser: Parser = Parser::new();
    assert_eq!(feed_bytewise(&mut parser, &stream), [ping1(), read1()]);
    assert_eq!(parser.stats().garbage_bytes, 9);
    assert_eq!(parser.stats().packets, 2);
}

#[test]
fn partial_headers_in_garbage_do_not_swallow_the_real_header() {
    // FF FF FD then the real FF FF FD 00: the first three bytes are garbage.
    let stream = concat(&[&[0xFF, 0xFF, 0xFD], common::PING, &[0xFF], &[0xFF, 0xFF], common::PING]);
    let mut parser: Parser = Parser::new();
    assert_eq!(feed(&mut parser, &stream), [ping1(), ping1()]);
    assert_eq!(parser.stats().garbage_bytes, 6);
}

#[test]
fn stuffed_header_pattern_is_never_a_header() {
    // Garbage that looks like a stuffed header, followed by a real packet.
    let stream = concat(&[&[0xFF, 0xFF, 0xFD, 0xFD, 0x00, 0x01, 0x03, 0x00], common::PING]);
    let mut parser: Parser = Parser::new();
    assert_eq!(feed(&mut parser, &stream), [ping1()]);
    assert_eq!(parser.stats().garbage_bytes, 8);
    assert_eq!(parser.stats().malformed + parser.stats().bad_crc, 0);

    // A packet whose payload holds the header pattern comes out whole, unstuffed.
    let mut buf = [0u8; 32];
    let payload = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01];
    let n = write(&mut buf, 7, 300, &payload).expect("fits");
    let got = feed_bytewise(&mut parser, &buf[..n]);
    let mut params = 300u16.to_le_bytes().to_vec();
    params.extend_from_slice(&payload);
    assert_eq!(got, [Got::Instruction { id: 7, instruction: Instruction::WRITE, params }]);
}

#[test]
fn bad_crc_is_counted_and_skipped() {
    let mut corrupt = common::PING.to_vec();
    corrupt[8] ^= 0x40;
    let stream = concat(&[&corrupt, common::READ]);
    let mut parser: Parser = Parser::new();
    assert_eq!(feed_bytewise(&mut parser, &stream), [read1()]);
    let stats = parser.stats();
    assert_eq!((stats.bad_crc, stats.packets, stats.garbage_bytes), (1, 1, 10));
}

#[test]
fn real_packets_inside_a_false_header_are_recovered() {
    // A false header announcing 32 more bytes swallows PING and READ and part of SYNC_READ;
    // when its CRC fails the parser rescans from the byte after the false header.
    let false_header = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x20, 0x00];
    let stream = concat(&[&false_header, common::PING, common::READ, common::SYNC_READ]);
    for bytewise in [false, true] {
        let mut parser: Parser = Parser::new();
        let got = if bytewise { feed_bytewise(&mut parser, &stream) } else { feed(&mut parser, &stream) };
        assert_eq!(got, [ping1(), read1(), sync_read12()], "bytewise {bytewise}");
        let stats = parser.stats();
        assert_eq!((stats.bad_crc, stats.garbage_bytes, stats.packets), (1, 7, 3));
    }
}

#[test]
fn backlog_is_drained_by_poll() {
    let false_header = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x20, 0x00];
    let stream = concat(&[&false_header, common::PING, common::READ, common::SYNC_READ]);
    let mut parser: Parser = Parser::new();
    let mut got = Vec::new();
    // Feed only up to the byte that completes the false frame (7 + 32 = 39 bytes).
    for &b in &stream[..39] {
        if let Some(p) = parser.push(b) {
            got.push(own(p));
        }
    }
    assert_eq!(got, [ping1()]);
    assert_eq!(parser.poll().map(own), Some(read1()));
    assert_eq!(parser.poll().map(own), None);
    assert_eq!(parser.buffered(), 8);
}

#[test]
fn overlong_announcement_is_rejected_at_once() {
    // LEN 0x0400 = 1024 exceeds a 256-byte parser; rejected after 7 bytes, not 1031.
    let overlong = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x00, 0x04];
    let mut parser: Parser<256> = Parser::new();
    assert_eq!(feed(&mut parser, &overlong), []);
    assert_eq!(parser.stats().overlong, 1);
    assert_eq!(parser.buffered(), 0);
    assert_eq!(feed(&mut parser, common::PING), [ping1()]);
    assert_eq!(parser.stats().garbage_bytes, 7);
}

#[test]
fn capacity_bounds_the_frame_size() {
    let mut parser: Parser<16> = Parser::new();
    assert_eq!(feed(&mut parser, common::SYNC_READ), [sync_read12()]);
    assert_eq!(feed(&mut parser, common::SYNC_WRITE), []);
    assert_eq!(parser.stats().overlong, 1);
    assert_eq!(feed(&mut parser, common::PING), [ping1()]);
}

#[test]
fn impossible_ids_and_lengths_are_malformed() {
    let bad_id = [0xFF, 0xFF, 0xFD, 0x00, 0xFF, 0x03, 0x00];
    let short_len = [0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x02, 0x00];
    let mut parser: Parser = Parser::new();
    let got = feed(&mut parser, &concat(&[&bad_id, &short_len, common::PING]));
    assert_eq!(got, [ping1()]);
    assert_eq!(parser.stats().malformed, 2);
    assert_eq!(parser.stats().garbage_bytes, 14);
}

#[test]
fn byte_accounting_adds_up() {
    let mut corrupt = common::READ.to_vec();
    corrupt[10] ^= 1;
    let stream = concat(&[
        &[1, 2, 3],
        common::PING,
        &corrupt,
        &[0xFF, 0xFF],
        common::SYNC_WRITE,
        &[0xFF, 0xFF, 0xFD, 0x00, 0x01],
    ]);
    let mut parser: Parser = Parser::new();
    let got = feed(&mut parser, &stream);
    assert_eq!(got.len(), 2);
    let delivered = (common::PING.len() + common::SYNC_WRITE.len()) as u64;
    let stats = parser.stats();
    assert_eq!(stats.packet_bytes, delivered);
    assert_eq!(stats.garbage_bytes + delivered + parser.buffered() as u64, stream.len() as u64);
    assert_eq!(parser.buffered(), 5);
    parser.reset();
    assert_eq!(parser.buffered(), 0);
    assert_eq!(parser.stats().garbage_bytes + delivered, stream.len() as u64);
}
