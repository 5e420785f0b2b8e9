//! The fake OpenCR on a simulated clock: identification, heartbeat watchdog, the firmware's
//! clamp and kinematics, torque, and what it refuses.

use lightseek_dxl::device::Device;
use lightseek_dxl::table::opencr;
use lightseek_dxl::units::opencr_velocity_command;
use lightseek_dxl::{Instruction, InstructionPacket, handle};
use lightseek_world::{DXL_VELOCITY_UNIT_RADPS, Pose2, Tb3Plant, Tb3PlantParams};
use tb3_sim::fake_opencr::{FakeOpencr, Geometry, HEARTBEAT_TIMEOUT_NS};
use tb3_sim::motor::Twist;

const MS: u64 = 1_000_000;
const T0: u64 = 1_000 * MS;
const BURGER: Geometry = Geometry { wheel_radius_m: 0.033, wheel_separation_m: 0.160 };

fn board() -> FakeOpencr {
    FakeOpencr::new(BURGER, T0)
}

fn beat(b: &mut FakeOpencr, now: u64, value: u8) {
    b.tick(now);
    assert_eq!(b.write(opencr::HEARTBEAT.address, &[value]), Ok(()));
}

fn cmd(b: &mut FakeOpencr, now: u64, v: f64, w: f64) {
    b.tick(now);
    let payload = opencr_velocity_command(v, w).expect("finite");
    assert_eq!(b.write(opencr::CMD_VELOCITY_ADDRESS, &payload), Ok(()));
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
    let handled = handle(&packet, core::slice::from_mut(&mut b), &mut reply).expect("fits");
    assert_eq!(handled.reply_len, 0);
}

#[test]
fn no_motion_before_a_heartbeat_then_the_command_runs() {
    let mut b = board();
    cmd(&mut b, T0 + 10 * MS, 0.1, 0.0);
    assert_eq!(b.wheel_command_radps(), (0.0, 0.0), "not connected yet: command ignored");
    assert!(b.truth().zeroed);
    beat(&mut b, T0 + 20 * MS, 1);
    cmd(&mut b, T0 + 30 * MS, 0.1, 0.0);
    let (l, r) = b.wheel_command_radps();
    // 0.1 m/s -> 126.37 units, truncated to 126 like the firmware.
    assert_eq!((l, r), (126.0 * DXL_VELOCITY_UNIT_RADPS, 126.0 * DXL_VELOCITY_UNIT_RADPS));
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
    b.tick(T0 + HEARTBEAT_TIMEOUT_NS - MS);
    assert!(!b.truth().zeroed);
    b.tick(T0 + HEARTBEAT_TIMEOUT_NS);
    assert!(b.truth().zeroed);
    assert_eq!(b.truth().command, Twist::ZERO);
    assert_eq!(b.wheel_command_radps(), (0.0, 0.0));
    assert_eq!(b.heartbeat_timeouts(), 1);
    b.tick(T0 + 2 * HEARTBEAT_TIMEOUT_NS);
    assert_eq!(b.heartbeat_timeouts(), 1, "counted once per stall");
    // Heartbeat back: still zero until a new command arrives.
    beat(&mut b, T0 + 1100 * MS, 2);
    assert_eq!(b.wheel_command_radps(), (0.0, 0.0));
    assert!(!b.truth().zeroed);
    cmd(&mut b, T0 + 1110 * MS, 0.05, 0.0);
    assert!(b.wheel_command_radps().0 > 0.0);
}

#[test]
fn commands_are_clamped_like_the_firmware() {
    assert!((BURGER.max_linear_mps() - 0.2108).abs() < 1e-4);
    assert!((BURGER.max_angular_radps() - 2.635).abs() < 1e-3);
    let mut b = board();
    beat(&mut b, T0, 1);
    cmd(&mut b, T0, -0.5, 9.0);
    let t = b.truth().command;
    assert_eq!(t.linear_mps, -BURGER.max_linear_mps());
    assert_eq!(t.angular_radps, BURGER.max_angular_radps());
    // Wheels: left (v - w L/2)/r clamps at the XL430 limit of 265 units.
    let (l, r) = b.wheel_command_radps();
    assert_eq!(l, -265.0 * DXL_VELOCITY_UNIT_RADPS);
    assert!(r.abs() < 0.1, "right {r}");
    // Turning in place: left backward, right forward.
    cmd(&mut b, T0, 0.0, 1.0);
    let (l, r) = b.wheel_command_radps();
    assert!(l < 0.0 && r > 0.0 && (l + r).abs() < 1e-12);
    assert_eq!(BURGER.wheel_raw(Twist { linear_mps: 0.0, angular_radps: 1.0 }), (-101, 101));
}

#[test]
fn torque_off_holds_the_wheels() {
    let mut b = board();
    beat(&mut b, T0, 1);
    cmd(&mut b, T0, 0.1, 0.0);
    assert_eq!(b.write(opencr::MOTOR_TORQUE_ENABLE.address, &[0]), Ok(()));
    assert_eq!(b.wheel_command_radps(), (0.0, 0.0));
    assert!(b.truth().zeroed);
    assert_eq!(b.write(opencr::MOTOR_TORQUE_ENABLE.address, &[1]), Ok(()));
    assert!(b.wheel_command_radps().0 > 0.0);
}

#[test]
fn present_values_and_millis_come_from_the_plant_and_clock() {
    let mut b = board();
    let mut plant = Tb3Plant::new(Tb3PlantParams::default(), Pose2::default()).expect("plant");
    for _ in 0..1000 {
        plant.step(0.001, 2.0, 3.0);
    }
    b.update_present(&plant);
    b.tick(T0 + 1234 * MS);
    let t = b.table();
    let (vl, vr) = plant.present_velocity_raw();
    let (pl, pr) = plant.encoder_ticks();
    assert_eq!(t.get_i32(opencr::PRESENT_VELOCITY_LEFT.address), Some(vl));
    assert_eq!(t.get_i32(opencr::PRESENT_VELOCITY_RIGHT.address), Some(vr));
    assert_eq!(t.get_i32(opencr::PRESENT_POSITION_LEFT.address), Some(pl));
    assert_eq!(t.get_i32(opencr::PRESENT_POSITION_RIGHT.address), Some(pr));
    assert!(pl > 1000 && pr > pl, "{pl} {pr}");
    assert_eq!(t.get_u32(opencr::MILLIS.address), Some(1234));
    // Read-only items stay read-only over the bus.
    let mut b = board();
    assert!(b.write(opencr::PRESENT_POSITION_LEFT.address, &[1, 2, 3, 4]).is_err());
}
