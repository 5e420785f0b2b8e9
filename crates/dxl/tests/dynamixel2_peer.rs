//! An independent client, the `dynamixel2` crate, against our parser + responder.
//!
//! `dynamixel2::Bus` only talks to a `serial2::SerialPort`, so the transport is an in-process
//! pseudo-terminal pair: the bus on one end, a thread running our `Parser` and `handle` on the
//! other. The host side is set to a nominal 300 baud because `dynamixel2` derives its reply
//! timeout from the baud rate (about 0.5 s for a short reply); a pty transfers instantly, so
//! the margin only guards against a loaded machine.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use dynamixel2::instructions::{Ping, SyncWriteData};
use dynamixel2::serial2::SerialPort;
use dynamixel2::{Bus, MotorError, ReadError, Response, TransferError};
use lightseek_dxl::instruction::{ping, read, sync_read, sync_write, write};
use lightseek_dxl::packet::Packet;
use lightseek_dxl::table::xl430;
use lightseek_dxl::{ControlTable, Parser, handle};

type Table = ControlTable<{ xl430::TABLE_LEN }>;

/// qemu-user (the aarch64 CI run) lacks the termios ioctls serial2 needs on a pty; the
/// cross-build script sets LIGHTSEEK_NO_PTY there. Native runs, the Pi's included, test.
fn no_pty() -> bool {
    let skip = std::env::var_os("LIGHTSEEK_NO_PTY").is_some();
    if skip {
        eprintln!("skipped: LIGHTSEEK_NO_PTY is set (no pty under qemu-user)");
    }
    skip
}

fn xl430_table(id: u8) -> Table {
    let mut t = Table::from_items(xl430::ITEMS).expect("layout fits");
    t.set_u16(xl430::MODEL_NUMBER.address, xl430::MODEL).expect("in range");
    t.set_u8(xl430::FIRMWARE_VERSION.address, 45).expect("in range");
    t.set_u8(xl430::ID_ITEM.address, id).expect("in range");
    t
}

/// A `dynamixel2` bus wired to our responder serving two XL430 tables.
struct Peer {
    bus: Bus<Vec<u8>, Vec<u8>>,
    stop: Arc<AtomicBool>,
    received: Arc<Mutex<Vec<u8>>>,
    responder: Option<JoinHandle<[Table; 2]>>,
}

impl Peer {
    fn start(mut devices: [Table; 2]) -> Self {
        let (mut device_port, mut host_port) = SerialPort::pair().expect("pty pair");
        let mut settings = host_port.get_configuration().expect("termios");
        settings.set_baud_rate(300).expect("baud");
        host_port.set_configuration(&settings).expect("termios");
        device_port.set_read_timeout(Duration::from_millis(20)).expect("timeout");
        let bus = Bus::with_buffers(host_port, vec![0; 1024], vec![0; 1024]).expect("bus");
        assert_eq!(bus.baud_rate(), 300);
        let stop = Arc::new(AtomicBool::new(false));
        let received = Arc::new(Mutex::new(Vec::new()));
        let responder = {
            let stop = Arc::clone(&stop);
            let received = Arc::clone(&received);
            std::thread::spawn(move || {
                let mut parser: Parser = Parser::new();
                let mut input = [0u8; 256];
                while !stop.load(Ordering::Relaxed) {
                    let n = match device_port.read(&mut input) {
                        Ok(n) => n,
                        Err(e) if matches!(e.kind(), std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock) => {
                            continue;
                        }
                        Err(e) => panic!("responder read failed: {e}"),
                    };
                    received.lock().expect("lock").extend_from_slice(&input[..n]);
                    let mut replies = Vec::new();
                    parser.push_slice(&input[..n], |packet| {
                        if let Packet::Instruction(packet) = packet {
                            let mut out = [0u8; 1024];
                            let handled = handle(&packet, &mut devices, &mut out).expect("reply fits");
                            replies.extend_from_slice(&out[..handled.reply_len]);
                        }
                    });
                    if !replies.is_empty() {
                        device_port.write_all(&replies).expect("reply written");
                    }
                }
                devices
            })
        };
        Self { bus, stop, received, responder: Some(responder) }
    }

    fn wheels() -> Self {
        Self::start([xl430_table(xl430::LEFT_ID), xl430_table(xl430::RIGHT_ID)])
    }

    /// Stops the responder and returns the tables and every byte it received.
    fn finish(mut self) -> ([Table; 2], Vec<u8>) {
        self.stop.store(true, Ordering::Relaxed);
        let tables = self.responder.take().expect("running").join().expect("responder ok");
        let received = std::mem::take(&mut *self.received.lock().expect("lock"));
        (tables, received)
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(responder) = self.responder.take() {
            // A responder that panicked has already failed the test that drove it.
            responder.join().ok();
        }
    }
}

#[test]
fn ping_reports_model_and_firmware() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    let reply = peer.bus.ping(2).expect("ping answered");
    assert_eq!(reply, Response { motor_id: 2, alert: false, data: Ping { model: 1060, firmware: 45 } });
}

#[test]
fn write_then_read_back() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    let reply = peer.bus.write_u32(1, xl430::GOAL_VELOCITY.address, (-123i32) as u32).expect("write answered");
    assert_eq!(reply.motor_id, 1);
    let reply = peer.bus.read_u32(1, xl430::GOAL_VELOCITY.address).expect("read answered");
    assert_eq!(reply.data as i32, -123);
    let reply = peer.bus.read(2, xl430::GOAL_VELOCITY.address, 4).expect("read answered");
    assert_eq!(reply.data, [0, 0, 0, 0]);
    let (tables, _) = peer.finish();
    assert_eq!(tables[0].get_i32(xl430::GOAL_VELOCITY.address), Some(-123));
}

#[test]
fn device_errors_reach_the_client() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    match peer.bus.write_u32(1, xl430::PRESENT_POSITION.address, 5) {
        Err(TransferError::ReadError(ReadError::MotorError(MotorError { raw }))) => assert_eq!(raw, 7),
        other => panic!("expected an access error, got {other:?}"),
    }
    match peer.bus.read(2, 250, 10) {
        Err(TransferError::ReadError(ReadError::MotorError(e))) => assert_eq!(e.error_number(), 4),
        other => panic!("expected a data range error, got {other:?}"),
    }
}

#[test]
fn sync_write_then_sync_read() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    let goals = [
        SyncWriteData { motor_id: 1, data: 200i32.to_le_bytes() },
        SyncWriteData { motor_id: 2, data: (-200i32).to_le_bytes() },
    ];
    peer.bus.sync_write(xl430::GOAL_VELOCITY.address, 4, &goals).expect("sent");
    let replies = peer.bus.sync_read(&[2, 1], xl430::GOAL_VELOCITY.address, 4).expect("both answered");
    let got: Vec<(u8, i32)> = replies
        .iter()
        .map(|r| (r.motor_id, i32::from_le_bytes(r.data.as_slice().try_into().expect("4 bytes"))))
        .collect();
    assert_eq!(got, [(2, -200), (1, 200)]);
}

#[test]
fn header_pattern_in_data_survives_both_directions() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    let data = [0xFF, 0xFF, 0xFD, 0x00];
    peer.bus.write(1, xl430::GOAL_VELOCITY.address, &data).expect("write answered");
    let reply = peer.bus.read(1, xl430::GOAL_VELOCITY.address, 4).expect("read answered");
    assert_eq!(reply.data, data);
    let (tables, received) = peer.finish();
    assert_eq!(tables[0].get(xl430::GOAL_VELOCITY.address, 4), Some(&data[..]));
    // dynamixel2 stuffed it on the way out.
    assert!(received.windows(5).any(|w| w == [0xFF, 0xFF, 0xFD, 0xFD, 0x00]));
}

#[test]
fn silence_for_an_unserved_id_is_a_timeout() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    match peer.bus.ping(9) {
        Err(TransferError::ReadError(ReadError::Io(e))) => assert_eq!(e.kind(), std::io::ErrorKind::TimedOut),
        other => panic!("expected a timeout, got {other:?}"),
    }
}

#[test]
fn dynamixel2_sends_exactly_what_our_encoders_produce() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    peer.bus.ping(1).expect("answered");
    peer.bus.read(2, 132, 4).expect("answered");
    peer.bus.write(1, 104, &[0x10, 0xFF, 0xFF, 0xFD]).expect("answered");
    peer.bus.sync_read(&[1, 2], 132, 4).expect("answered");
    let goals = [SyncWriteData { motor_id: 1, data: [1, 2, 3, 4] }, SyncWriteData { motor_id: 2, data: [5, 6, 7, 8] }];
    peer.bus.sync_write(104, 4, &goals).expect("sent");
    // A last round trip makes sure the Sync Write reached the responder before it stops.
    peer.bus.ping(2).expect("answered");
    let (_, received) = peer.finish();

    let mut expected = Vec::new();
    let mut buf = [0u8; 64];
    let mut add = |n: usize, buf: &[u8]| expected.extend_from_slice(&buf[..n]);
    add(ping(&mut buf, 1).expect("fits"), &buf);
    add(read(&mut buf, 2, 132, 4).expect("fits"), &buf);
    add(write(&mut buf, 1, 104, &[0x10, 0xFF, 0xFF, 0xFD]).expect("fits"), &buf);
    add(sync_read(&mut buf, 132, 4, &[1, 2]).expect("fits"), &buf);
    add(sync_write(&mut buf, 104, 4, [(1, &[1u8, 2, 3, 4][..]), (2, &[5u8, 6, 7, 8][..])]).expect("fits"), &buf);
    add(ping(&mut buf, 2).expect("fits"), &buf);
    assert_eq!(received, expected);
}

/// dynamixel2 0.9 does not stuff `FF FF FF FD` (its pattern matcher restarts on the third FF;
/// the ROBOTIS SDK and our encoder do stuff it), and for the same reason it would not unstuff
/// our reply to a read of those bytes. Its unstuffed write must still decode correctly here.
#[test]
fn unstuffed_ff_ff_ff_fd_from_dynamixel2_still_decodes() {
    if no_pty() {
        return;
    }
    let mut peer = Peer::wheels();
    let data = [0xFF, 0xFF, 0xFF, 0xFD];
    peer.bus.write(1, xl430::GOAL_VELOCITY.address, &data).expect("write answered");
    let (tables, _) = peer.finish();
    assert_eq!(tables[0].get(xl430::GOAL_VELOCITY.address, 4), Some(&data[..]));
}
