//! The tick's fleet input (docs/derivation.md section 8): whatever the neighbours report,
//! finite or not, sensible or hostile, the command stays finite and within the drive's
//! limits; and a robot with neighbours far away commands what a robot alone does.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_control::{Control, LightReading, Neighbour, WheelReading, presets};
use lightseek_tb3::{DriveLimits, MAX_WHEEL_RADPS};

fn control() -> Control {
    Control::new(&presets::load_controller("tb3").unwrap().validate().unwrap(), 0)
}

/// A lamp 2 m ahead along x, as the robot's sensor sees it from its odometry (the robot
/// moves only by what its wheels report here: a fixed crawl).
fn lux(x_m: f64) -> f64 {
    let d = 2.0 - x_m;
    500.0 / (d * d + 0.25) + 20.0
}

/// Runs `ticks` 10 ms ticks with a 50 Hz sensor and both wheels turning 3 ticks per tick, the
/// neighbours of `reports(k)` handed to tick `k`; every command.
fn run(ticks: u64, reports: impl Fn(u64, u64) -> Vec<Neighbour>) -> Vec<[f64; 4]> {
    let mut c = control();
    let mut out = Vec::new();
    let mut seq = 0;
    let per_tick_m = 3.0 / 4096.0 * std::f64::consts::TAU * 0.033;
    for k in 1..=ticks {
        let now = k * 10_000_000;
        let light = (k % 2 == 0).then(|| {
            seq += 1;
            LightReading { seq, t_read_ns: now, value_raw: lux(per_tick_m * k as f64), first_after_reset: false }
        });
        let wheels = WheelReading { seq: k, t_ns: now, left_ticks: 3 * k as i32, right_ticks: 3 * k as i32 };
        let o = c.tick(now, light, Some(wheels), &reports(k, now));
        let cmd = o.command;
        out.push([cmd.left_radps, cmd.right_radps, cmd.linear_mps, cmd.angular_radps]);
    }
    out
}

fn within_limits(cmds: &[[f64; 4]]) {
    let l = DriveLimits::TB3_BURGER;
    for (k, c) in cmds.iter().enumerate() {
        assert!(c.iter().all(|v| v.is_finite()), "tick {k}: {c:?}");
        assert!(c[0].abs() <= MAX_WHEEL_RADPS + 1e-9 && c[1].abs() <= MAX_WHEEL_RADPS + 1e-9, "tick {k}: {c:?}");
        assert!(c[2].abs() <= l.max_linear_mps + 1e-9, "tick {k}: {c:?}");
        assert!(c[3].abs() <= l.max_angular_radps + 1e-9, "tick {k}: {c:?}");
    }
}

fn hostile(k: u64, now: u64) -> Vec<Neighbour> {
    let big = 1e300;
    let base = Neighbour {
        id: 2,
        t_sample_ns: now,
        point: [0.1, 0.0],
        pos_bound_m: 0.0,
        value_raw: 1e9,
        grad: [big, -big],
        cov: [[1e-300, 0.0], [0.0, 1e-300]],
        position_valid: true,
        estimate_valid: true,
        ..Neighbour::default()
    };
    let mut v = vec![base];
    // Non-finite fields, negative bounds, a table's worth of ids, a report from the future.
    v.push(Neighbour { id: 3, point: [f64::NAN, 0.0], ..base });
    v.push(Neighbour { id: 4, grad: [f64::INFINITY, 0.0], ..base });
    v.push(Neighbour { id: 5, pos_bound_m: -1.0, ..base });
    v.push(Neighbour { id: 6, cov: [[-1.0, 5.0], [5.0, -1.0]], point: [0.2, 0.05], ..base });
    v.push(Neighbour { id: 7 + (k % 20) as u32, point: [big, big], pos_bound_m: big, ..base });
    v.push(Neighbour { id: 30, t_sample_ns: u64::MAX, found: true, ..base });
    v
}

#[test]
fn hostile_reports_never_command_beyond_the_limits_nor_anything_non_finite() {
    let cmds = run(3000, hostile);
    within_limits(&cmds);
    // It still drives (the separation pushes it away from the neighbour on top of it).
    assert!(cmds.iter().filter(|c| c[2] != 0.0 || c[3] != 0.0).count() > 2000);
}

#[test]
fn a_neighbour_out_of_every_disc_with_no_estimate_changes_nothing() {
    let alone = run(2000, |_, _| Vec::new());
    within_limits(&alone);
    // 50 m away, its estimate not valid: no disc reaches, nothing is fused.
    let far = run(2000, |_, now| {
        vec![Neighbour {
            id: 2,
            t_sample_ns: now,
            point: [0.0, 50.0],
            value_raw: 1.0,
            position_valid: true,
            ..Neighbour::default()
        }]
    });
    assert_eq!(alone, far);
}
