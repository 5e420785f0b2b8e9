//! The control tick allocates nothing: counted with a global allocator.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::{ControllerParams, DiffDriveGeometry, DriveLimits, Esc, Measurement, Odometry, Pose};
use lightseek_testkit::{CountingAlloc, allocations_during};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

#[test]
fn tick_allocates_nothing() {
    let mut esc = Esc::new(ControllerParams::seed_sim()).unwrap();
    let g = DiffDriveGeometry::TB3_BURGER;
    let limits = DriveLimits::TB3_BURGER;
    let mut odo = Odometry::new(g, 4096, Pose::default());
    let mut sum = 0.0;
    let n = allocations_during(|| {
        for i in 0..20_000_u32 {
            let t = f64::from(i) * 0.001;
            let value = if i == 5000 { f64::NAN } else { 8.0 + (0.3 * t).sin() };
            let o = esc.step(t, (i % 10 == 0).then_some(Measurement { t_s: t, value }));
            let pose = odo.update(i as i32, 2 * i as i32);
            let cmd = lightseek_core::drive_command(o.ux_mps, o.uy_mps, pose.theta_rad, &g, &limits);
            sum += cmd.wheels.left_radps;
        }
    });
    assert!(sum.is_finite());
    assert_eq!(n, 0, "the tick allocated {n} times");
}
