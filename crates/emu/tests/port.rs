//! The port layer: bytes in through the parser to the device, replies out through the
//! fault model, command writes flagged, device errors counted.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_dxl::instruction::{ping, read, sync_write};
use lightseek_dxl::table::{opencr, xl430};
use lightseek_dxl::units::opencr_velocity_command;
use lightseek_dxl::{Packet, Parser, instruction};
use lightseek_emu::{MotorBus, MotorDevice, MotorFaults, boot};
use lightseek_tb3::MotorKind;

fn encode(f: impl FnOnce(&mut [u8]) -> Result<usize, lightseek_dxl::EncodeError>) -> Vec<u8> {
    let mut buf = [0u8; 256];
    let n = f(&mut buf).expect("encodes");
    buf[..n].to_vec()
}

/// (ids of the received instructions, command flags, reply bytes) for one feed.
fn feed(bus: &mut MotorBus<impl MotorDevice>, bytes: &[u8], faults: MotorFaults) -> (Vec<u8>, Vec<bool>, Vec<u8>) {
    let (mut ids, mut commands, mut replies) = (Vec::new(), Vec::new(), Vec::new());
    bus.receive(bytes, 0, faults, |ex| {
        ids.push(ex.packet.id);
        commands.push(ex.command);
        replies.extend_from_slice(ex.reply);
    })
    .expect("handled");
    (ids, commands, replies)
}

fn statuses(bytes: &[u8]) -> (Vec<(u8, Vec<u8>)>, u64) {
    let mut parser: Parser<1024> = Parser::new();
    let mut out = Vec::new();
    parser.push_slice(bytes, |p| {
        if let Packet::Status(s) = p {
            out.push((s.id, s.params.to_vec()));
        }
    });
    (out, parser.stats().bad_crc)
}

#[test]
fn the_opencr_answers_through_the_faults_and_flags_command_writes() {
    let mut bus = MotorBus::new(boot(MotorKind::Opencr, 0).expect("boots"));
    assert_eq!(bus.device().kind(), MotorKind::Opencr);
    let model = encode(|b| read(b, opencr::ID, 0, 2));
    let (ids, commands, reply) = feed(&mut bus, &model, MotorFaults::NONE);
    assert_eq!((ids, commands), (vec![200], vec![false]));
    assert_eq!(statuses(&reply), (vec![(200, vec![0x00, 0x50])], 0));
    let (_, _, reply) = feed(&mut bus, &model, MotorFaults::BAD_CRC);
    assert_eq!(statuses(&reply), (vec![], 1));
    let (ids, _, reply) = feed(&mut bus, &model, MotorFaults::SILENT);
    assert_eq!((ids.len(), reply.len()), (1, 0), "a silent device still receives");
    let payload = opencr_velocity_command(0.1, 0.0).expect("finite");
    let velocity = encode(|b| instruction::write(b, opencr::ID, opencr::CMD_VELOCITY_ADDRESS, &payload));
    let (_, commands, _) = feed(&mut bus, &velocity, MotorFaults::NONE);
    assert_eq!(commands, [true]);
    // Two packets in one feed, split anywhere.
    let both = [model.clone(), velocity].concat();
    let (ids, commands, _) = feed(&mut bus, &both[..5], MotorFaults::NONE);
    assert!(ids.is_empty() && commands.is_empty());
    let (ids, commands, _) = feed(&mut bus, &both[5..], MotorFaults::NONE);
    assert_eq!((ids, commands), (vec![200, 200], vec![false, true]));
    assert_eq!(bus.stats().packets, 6);
    assert_eq!(bus.stats().device_errors, 0);
}

#[test]
fn the_xl430_pair_answers_pings_and_takes_sync_writes() {
    let mut bus = MotorBus::new(boot(MotorKind::Xl430, 0).expect("boots"));
    let (_, _, reply) = feed(&mut bus, &encode(|b| ping(b, 2)), MotorFaults::WRONG_ID);
    let (got, bad) = statuses(&reply);
    assert_eq!((got.len(), got[0].0, bad), (1, 3, 0), "answered as id 3");
    let goals =
        encode(|b| sync_write(b, xl430::GOAL_VELOCITY.address, 4, [(1, &[1, 0, 0, 0][..]), (2, &[2, 0, 0, 0][..])]));
    let (_, commands, reply) = feed(&mut bus, &goals, MotorFaults::NONE);
    assert_eq!((commands, reply.len()), (vec![true], 0));
    bus.reset();
    assert_eq!(bus.crc_errors(), 0);
}
