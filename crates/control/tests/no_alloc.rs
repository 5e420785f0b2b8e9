//! The control tick allocates nothing, the conversion of the bus's payloads included: counted
//! with a global allocator.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_control::{Control, LightReading, WheelReading, presets};
use lightseek_msg::{LightSample, WheelState};
use lightseek_testkit::{CountingAlloc, allocations_during};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn tick_allocates_nothing() {
    let mut cfg = presets::load_controller("tb3").unwrap();
    cfg.dt_s = 0.01;
    cfg.sample_timeout_s = Some(0.06);
    cfg.frozen_timeout_s = 1.0;
    let mut c = Control::new(&cfg.validate().unwrap(), 0);
    let mut light = LightSample::zeroed();
    let mut wheels = WheelState::zeroed();
    let mut sum = 0.0;
    let n = allocations_during(|| {
        for k in 1..=20_000_u64 {
            let now = k * 10_000_000;
            if k % 2 == 0 && !(5000..5100).contains(&k) {
                light.seq += 1;
                light.t_read_ns = now;
                light.value = if k == 7000 { f64::NAN } else { 100.0 + (k as f64 * 0.01).sin() };
            }
            wheels.seq += 1;
            wheels.left_ticks = wheels.left_ticks.wrapping_add(3);
            wheels.right_ticks = wheels.right_ticks.wrapping_add(5);
            let readings = std::slice::from_ref(&light).iter().map(LightReading::from);
            let out = c.tick(now, readings, Some(WheelReading::from(&wheels)), &[]);
            sum += out.command.left_radps + out.telemetry.a_x;
        }
    });
    assert!(sum.is_finite());
    assert_eq!(n, 0, "the tick allocated {n} times");
}
