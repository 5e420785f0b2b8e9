//! The fake OpenCR on a simulated clock: identification, heartbeat watchdog, the firmware's
//! clamp and kinematics, torque, and what it refuses.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_dxl::device::Device;
use lightseek_dxl::table::opencr;
use lightseek_dxl::units::opencr_velocity_command;
use lightseek_dxl::{Instruction, InstructionPacket};
use lightseek_emu::firmware::wheel_goal_raw;
use lightseek_emu::opencr::HEARTBEAT_TIMEOUT_NS;
use lightseek_emu::{FakeOpencr, MotorDevice, PresentWheels};
use lightseek_tb3::{OPENCR_MAX_ANGULAR_RADPS, OPENCR_MAX_LINEAR_MPS, RADPS_PER_VELOCITY_UNIT as U, Twist};

const MS: u64 = 1_000_000;
const T0: u64 = 1_000 * MS;

fn board() -> FakeOpencr {
    FakeOpencr::new(T0).expect("boots")
}

fn tick(b: &mut FakeOpencr, now: u64) {
    b.tick(now).expect("tick");
}

fn beat(b: &mut FakeOpencr, now: u64, value: u8) {
    tick(b, now);
    assert_eq!(b.write(opencr::HEARTBEAT.address, &[value]), Ok(()));
}

fn cmd(b: &mut FakeOpencr, now: u64, v: f64, w: f64) {
    tick(b, now);
    let payload = opencr_velocity_command(v, w).expect("finite");
    assert_eq!(b.write(opencr::CMD_VELOCITY_ADDRESS, &payload), Ok(()));
}

/// The wheel command as `(left, right)` rad/s.
fn wheels(b: &FakeOpencr) -> (f64, f64) {
    let w = b.wheel_command();
    (w.left_radps, w.right_radps)
}

#[test]
fn identifies_as_id_200_model_0x5000() {
    let mut b = board();
    assert_eq!(b.id(), 200);
    assert_eq!(b.ping_reply().model_number, 0x5000);
    let mut out = [0u8; 2];
    assert_eq!(b.read(0, &mut out), Ok(()));
    assert_eq!(out, [0x00, 0x50]);
    assert!(b.supports(Instruction::WRITE) && !b.supports(Instruction::SYNC_READ));
    // A broadcast Sync Read gets no answer from the OpenCR.
    let params = [136, 0, 4, 0, 200];
    let packet = InstructionPacket { id: 0xFE, instruction: Instruction::SYNC_READ, params: &params };
    let mut reply = [0u8; 64];
    let handled = MotorDevice::handle(&mut b, &packet, T0, &mut reply).expect("fits");
    assert_eq!(handled.reply_len, 0);
}

#[test]
fn a_preset_model_number_is_what_the_host_reads() {
    let mut b = board();
    assert!(b.table_mut().set_u16(opencr::MODEL_NUMBER.address, 0x1234).is_ok());
    assert_eq!(b.ping_reply().model_number, 0x1234);
    let mut out = [0u8; 2];
    assert_eq!(b.read(0, &mut out), Ok(()));
    assert_eq!(out, [0x34, 0x12]);
}

#[test]
fn no_motion_before_a_heartbeat_then_the_command_runs() {
    let mut b = board();
    cmd(&mut b, T0 + 10 * MS, 0.1, 0.0);
    assert_eq!(wheels(&b), (0.0, 0.0), "not connected yet: command ignored");
    assert!(b.truth().zeroed);
    beat(&mut b, T0 + 20 * MS, 1);
    cmd(&mut b, T0 + 30 * MS, 0.1, 0.0);
    // 0.1 m/s -> 126.37 units, truncated to 126 like the firmware.
    assert_eq!(wheels(&b), (126.0 * U, 126.0 * U));
    assert_eq!(b.truth().command, Twist { linear_mps: 0.1, angular_radps: 0.0 });
    assert!(!b.truth().zeroed);
}

#[test]
fn a_stalled_heartbeat_zeroes_after_500_ms_and_counts() {
    let mut b = board();
    beat(&mut b, T0, 1);
    cmd(&mut b, T0, 0.2, 1.0);
    // The same value again is not a heartbeat.
    beat(&mut b, T0 + 300 * MS, 1);
    tick(&mut b, T0 + HEARTBEAT_TIMEOUT_NS - MS);
    assert!(!b.truth().zeroed);
    tick(&mut b, T0 + HEARTBEAT_TIMEOUT_NS);
    assert!(b.truth().zeroed);
    assert_eq!(b.truth().command, Twist::ZERO);
    assert_eq!(wheels(&b), (0.0, 0.0));
    assert_eq!(b.heartbeat_timeouts(), 1);
    assert_eq!(b.watchdog_events(), 1);
    tick(&mut b, T0 + 2 * HEARTBEAT_TIMEOUT_NS);
    assert_eq!(b.heartbeat_timeouts(), 1, "counted once per stall");
    // Heartbeat back: still zero until a new command arrives.
    beat(&mut b, T0 + 1100 * MS, 2);
    assert_eq!(wheels(&b), (0.0, 0.0));
    assert!(!b.truth().zeroed);
    cmd(&mut b, T0 + 1110 * MS, 0.05, 0.0);
    assert!(wheels(&b).0 > 0.0);
}

#[test]
fn commands_are_clamped_like_the_firmware() {
    assert!((OPENCR_MAX_LINEAR_MPS - 0.2108).abs() < 1e-4);
    assert!((OPENCR_MAX_ANGULAR_RADPS - 2.635).abs() < 1e-3);
    let mut b = board();
    beat(&mut b, T0, 1);
    cmd(&mut b, T0, -0.5, 9.0);
    let t = b.truth().command;
    assert_eq!(t.linear_mps, -OPENCR_MAX_LINEAR_MPS);
    assert_eq!(t.angular_radps, OPENCR_MAX_ANGULAR_RADPS);
    // Wheels: left (v - w L/2)/r clamps at the XL430 limit of 265 units.
    let (l, r) = wheels(&b);
    assert_eq!(l, -265.0 * U);
    assert!(r.abs() < 0.1, "right {r}");
    // Turning in place: left backward, right forward.
    cmd(&mut b, T0, 0.0, 1.0);
    let (l, r) = wheels(&b);
    assert!(l < 0.0 && r > 0.0 && (l + r).abs() < 1e-12);
    assert_eq!(wheel_goal_raw(Twist { linear_mps: 0.0, angular_radps: 1.0 }), (-101, 101));
}

#[test]
fn torque_off_holds_the_wheels() {
    let mut b = board();
    beat(&mut b, T0, 1);
    cmd(&mut b, T0, 0.1, 0.0);
    assert_eq!(b.write(opencr::MOTOR_TORQUE_ENABLE.address, &[0]), Ok(()));
    assert_eq!(wheels(&b), (0.0, 0.0));
    assert!(b.truth().zeroed);
    assert_eq!(b.write(opencr::MOTOR_TORQUE_ENABLE.address, &[1]), Ok(()));
    assert!(wheels(&b).0 > 0.0);
}

#[test]
fn present_values_and_millis_come_from_the_plant_and_clock() {
    let mut b = board();
    // The plant's encoders and speeds, as tb3-sim passes them after 1 s at (2, 3) rad/s.
    let present = PresentWheels { left_ticks: 1304, right_ticks: 1956, left_velocity_raw: 83, right_velocity_raw: 125 };
    b.update_present(present).expect("present");
    tick(&mut b, T0 + 1234 * MS);
    let t = b.table();
    assert_eq!(t.get_i32(opencr::PRESENT_VELOCITY_LEFT.address), Some(83));
    assert_eq!(t.get_i32(opencr::PRESENT_VELOCITY_RIGHT.address), Some(125));
    assert_eq!(t.get_i32(opencr::PRESENT_POSITION_LEFT.address), Some(1304));
    assert_eq!(t.get_i32(opencr::PRESENT_POSITION_RIGHT.address), Some(1956));
    assert_eq!(t.get_u32(opencr::MILLIS.address), Some(1234));
    // Read-only items stay read-only over the bus.
    let mut b = board();
    assert!(b.write(opencr::PRESENT_POSITION_LEFT.address, &[1, 2, 3, 4]).is_err());
}
