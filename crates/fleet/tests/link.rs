//! The link's core between two and more robots, with numbers worked by hand from the shared
//! frames (docs/fleet.md, "The shared frame").
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a panic is the failure report

use std::f64::consts::PI;

use lightseek_fleet::wire::flags;
use lightseek_fleet::{FleetMessage, LinkCore, LinkParams, MAX_PEERS, Rejection, WireError};
use lightseek_msg::{EstimateFlags, GradientEstimate, ModeState, PeerFlags};
use lightseek_tb3::Pose;

/// Realtime minus monotonic on the test "host".
const UNIX_OFFSET_NS: i64 = 1_766_534_400_000_000_000;
const S: u64 = 1_000_000_000;

fn estimate(t_ns: u64, x_m: f64, y_m: f64, theta_rad: f64) -> GradientEstimate {
    GradientEstimate {
        t_ns,
        t_sample_ns: t_ns - 5_000_000,
        t0_ns: 1_000,
        x_m,
        y_m,
        theta_rad,
        value_raw: 180.0,
        f: 180f64.ln(),
        grad_x: 1.0,
        grad_y: 0.0,
        p_xx: 0.04,
        p_xy: 0.01,
        p_yy: 0.09,
        flags: EstimateFlags::VALID,
        ..GradientEstimate::zeroed()
    }
}

/// Robot 1 at (3, -0.5) and robot 2 at (3, 0.5), both facing the lamp at the origin.
fn pair() -> (LinkCore, LinkCore) {
    let a = LinkCore::new(LinkParams::new(1, Pose::new(3.0, -0.5, PI)), 11);
    let b = LinkCore::new(LinkParams::new(2, Pose::new(3.0, 0.5, PI)), 22);
    (a, b)
}

#[test]
fn a_peer_lands_in_this_robots_frame() {
    let (mut a, mut b) = pair();
    // Robot 2 has driven 1 m straight ahead (its sensor point 1 m out in its odometry):
    // (2, 0.5) in the shared frame, which is (1, -1) in robot 1's odometry frame.
    b.on_estimate(&estimate(10 * S, 1.0, 0.0, 0.0));
    b.on_mode(&ModeState { mode: 2, ..ModeState::zeroed() });
    let m = b.message(10 * S, UNIX_OFFSET_NS).unwrap();
    assert_eq!((m.robot_id, m.mode, m.seq, m.boot), (2, 2, 1, 22));
    assert_eq!(m.flags, flags::POSITION_VALID | flags::ESTIMATE_VALID);
    assert!((f64::from(m.x_m) - 2.0).abs() < 1e-6 && (f64::from(m.y_m) - 0.5).abs() < 1e-6);
    // Its gradient (1, 0) in its own frame points along -x in the shared one.
    assert!((f64::from(m.grad_x) + 1.0).abs() < 1e-6 && f64::from(m.grad_y).abs() < 1e-6);
    assert_eq!(m.t_unix_ns, (10 * S - 5_000_000).saturating_add_signed(UNIX_OFFSET_NS));

    let p = a.receive(2, &m.encode(), 10 * S + 20_000_000, UNIX_OFFSET_NS).unwrap();
    assert_eq!((p.robot_id, p.mode, p.peer_seq), (2, 2, 1));
    assert!((p.x_m - 1.0).abs() < 1e-6 && (p.y_m + 1.0).abs() < 1e-6, "({}, {})", p.x_m, p.y_m);
    assert!(p.heading_rad.abs() < 1e-6);
    assert!((p.grad_x - 1.0).abs() < 1e-6 && p.grad_y.abs() < 1e-6);
    // Both frames face the same way: the covariance comes back as it was sent.
    assert!((p.p_xx - 0.04).abs() < 1e-7 && (p.p_xy - 0.01).abs() < 1e-7 && (p.p_yy - 0.09).abs() < 1e-7);
    assert_eq!(p.age_ns, 25_000_000);
    assert_eq!(p.t_sample_ns, 10 * S - 5_000_000);
    assert_eq!(p.flags, PeerFlags::POSITION_VALID | PeerFlags::ESTIMATE_VALID);
    assert_eq!(a.counters().accepted, 1);
    assert_eq!(a.peers().map(|q| q.id).collect::<Vec<_>>(), vec![2]);
}

#[test]
fn a_turned_frame_turns_the_covariance() {
    // Robot 2 faces +y in the shared frame: its x variance is the shared y variance.
    let mut a = LinkCore::new(LinkParams::new(1, Pose::new(0.0, 0.0, 0.0)), 1);
    let mut b = LinkCore::new(LinkParams::new(2, Pose::new(1.0, 0.0, PI / 2.0)), 2);
    let mut e = estimate(S, 0.0, 0.0, 0.0);
    (e.p_xx, e.p_xy, e.p_yy) = (0.04, 0.0, 0.01);
    b.on_estimate(&e);
    let m = b.message(S, 0).unwrap();
    assert!((f64::from(m.p_xx) - 0.01).abs() < 1e-7 && (f64::from(m.p_yy) - 0.04).abs() < 1e-7);
    assert!((f64::from(m.grad_y) - 1.0).abs() < 1e-6);
    let p = a.receive(2, &m.encode(), S, 0).unwrap();
    assert!((p.x_m - 1.0).abs() < 1e-6 && p.y_m.abs() < 1e-6);
    assert!((p.heading_rad - PI / 2.0).abs() < 1e-6);
}

#[test]
fn what_is_refused_and_why() {
    let (mut a, mut b) = pair();
    b.on_estimate(&estimate(10 * S, 1.0, 0.0, 0.0));
    let m1 = b.message(10 * S, UNIX_OFFSET_NS).unwrap();
    let now = 10 * S;
    // On another robot's key.
    assert_eq!(a.receive(3, &m1.encode(), now, UNIX_OFFSET_NS), Err(Rejection::IdMismatch { key: 3, message: 2 }));
    // Its own message back.
    let mut own = m1;
    own.robot_id = 1;
    assert_eq!(a.receive(1, &own.encode(), now, UNIX_OFFSET_NS), Err(Rejection::Own));
    // Bytes that are not a message.
    assert_eq!(a.receive(2, &[0u8; 10], now, UNIX_OFFSET_NS), Err(Rejection::Wire(WireError::Length { len: 10 })));
    // 1.2 s old, or 2 s ahead of this host's clock.
    assert_eq!(
        a.receive(2, &m1.encode(), now + 1_195_000_000, UNIX_OFFSET_NS),
        Err(Rejection::Stale { robot: 2, age_ms: 1200 })
    );
    assert_eq!(
        a.receive(2, &m1.encode(), now - 2 * S, UNIX_OFFSET_NS),
        Err(Rejection::Future { robot: 2, ahead_ms: 1995 })
    );
    // Accepted once; the same again is a duplicate.
    assert!(a.receive(2, &m1.encode(), now, UNIX_OFFSET_NS).is_ok());
    assert_eq!(a.receive(2, &m1.encode(), now, UNIX_OFFSET_NS), Err(Rejection::Old { robot: 2, seq: 1, last: 1 }));
    // The peer's link restarts: seq 1 again under a new boot is a restart, not a duplicate.
    let mut b2 = LinkCore::new(*b.params(), 23);
    b2.on_estimate(&estimate(11 * S, 1.0, 0.0, 0.0));
    let r = b2.message(11 * S, UNIX_OFFSET_NS).unwrap();
    assert_eq!(r.seq, 1);
    assert!(a.receive(2, &r.encode(), 11 * S, UNIX_OFFSET_NS).is_ok());
    let c = a.counters();
    assert_eq!((c.accepted, c.invalid, c.own, c.stale, c.old, c.peer_restarts), (2, 2, 1, 2, 1, 1));
}

#[test]
fn silence_forgets_and_liveliness_marks() {
    let (mut a, mut b) = pair();
    b.on_estimate(&estimate(S, 1.0, 0.0, 0.0));
    let m = b.message(S, 0).unwrap();
    a.receive(2, &m.encode(), S, 0).unwrap();
    a.on_alive(2, false);
    assert!(!a.peers().next().unwrap().alive);
    a.forget(S + 5 * S);
    assert_eq!(a.peers().count(), 1, "5 s is not yet more than forget_after");
    a.forget(S + 5 * S + 1);
    assert_eq!(a.peers().count(), 0);
}

#[test]
fn the_table_is_bounded() {
    let mut a = LinkCore::new(LinkParams::new(1, Pose::new(0.0, 0.0, 0.0)), 1);
    for id in 2..(2 + MAX_PEERS as u16) {
        let mut p = LinkCore::new(LinkParams::new(id, Pose::new(0.0, 0.0, 0.0)), 1);
        p.on_estimate(&estimate(S, 0.0, 0.0, 0.0));
        a.receive(id, &p.message(S, 0).unwrap().encode(), S, 0).unwrap();
    }
    let id = 2 + MAX_PEERS as u16;
    let mut p = LinkCore::new(LinkParams::new(id, Pose::new(0.0, 0.0, 0.0)), 1);
    p.on_estimate(&estimate(S, 0.0, 0.0, 0.0));
    assert_eq!(a.receive(id, &p.message(S, 0).unwrap().encode(), S, 0), Err(Rejection::Full));
}

#[test]
fn a_daemon_restart_loses_the_shared_frame() {
    let (mut a, mut b) = pair();
    b.on_estimate(&estimate(S, 1.0, 0.0, 0.0));
    a.on_estimate(&estimate(S, 0.5, 0.0, 0.0));
    assert!(a.message(S, 0).unwrap().has(flags::POSITION_VALID));
    // a's daemon restarts: a new t0, odometry from (0, 0) wherever the robot stands.
    let mut restarted = estimate(2 * S, 0.1, 0.0, 0.0);
    restarted.t0_ns = 5_000;
    a.on_estimate(&restarted);
    assert!(!a.frame_valid());
    let m = a.message(2 * S, 0).unwrap();
    assert!(!m.has(flags::POSITION_VALID));
    assert_eq!((m.x_m, m.y_m), (0.0, 0.0));
    // A peer is still tracked but cannot be placed in a frame that is lost.
    assert_eq!(a.receive(2, &b.message(S, 0).unwrap().encode(), S, 0), Err(Rejection::FrameLost));
    assert_eq!(a.peers().count(), 1);
}

#[test]
fn nothing_is_said_without_a_fresh_estimate() {
    let mut a = LinkCore::new(LinkParams::new(1, Pose::new(0.0, 0.0, 0.0)), 1);
    assert_eq!(a.message(S, 0), None);
    a.on_estimate(&estimate(S, 0.0, 0.0, 0.0));
    assert!(a.message(2 * S, 0).is_some());
    assert_eq!(a.message(2 * S + 1, 0), None, "the daemon's last record is over 1 s old");
    // A non-finite or invalid estimate is sent as position only.
    let mut e = estimate(3 * S, 0.0, 0.0, 0.0);
    e.p_xx = f64::NAN;
    a.on_estimate(&e);
    let m = a.message(3 * S, 0).unwrap();
    assert!(!m.has(flags::ESTIMATE_VALID) && m.has(flags::POSITION_VALID));
    assert_eq!((m.grad_x, m.p_xx), (0.0, 0.0));
    assert!(FleetMessage::decode(&m.encode()).is_ok());
}

#[test]
fn the_drift_bound_travels_with_the_position() {
    // Start measured within 2 cm and 0.05 rad, wheels within 2 %: after 1 m straight the
    // axle may be 0.02 + 0.05 x 1 + 0.02 x 1 = 0.09 m off, the sensor 0.1 m ahead of it
    // 0.05 x 0.1 more.
    let mut params = LinkParams::new(1, Pose::new(0.0, 0.0, 0.0));
    (params.start_position_error_m, params.start_heading_error_rad, params.wheel_radius_error) = (0.02, 0.05, 0.02);
    let mut a = LinkCore::new(params, 1);
    for i in 0..=100 {
        a.on_estimate(&estimate(S + i * 10_000_000, 0.1 + f64::from(i as u32) * 0.01, 0.0, 0.0));
    }
    assert!((a.position_bound_m() - 0.095).abs() < 1e-9, "{}", a.position_bound_m());
    let m = a.message(2 * S, 0).unwrap();
    assert!((f64::from(m.pos_bound_m) - 0.095).abs() < 1e-6);
    // A receiver adds its own bound to the peer's.
    let mut b = LinkCore::new(LinkParams::new(2, Pose::new(0.0, 1.0, 0.0)), 2);
    let p = b.receive(1, &m.encode(), 2 * S, 0).unwrap();
    assert!((p.pos_bound_m - 0.095).abs() < 1e-6);
}

#[test]
fn random_and_mutated_bytes_are_refused_or_give_finite_records() {
    // A small xorshift so the sweep is the same every run (the fuzz target, fuzz/fuzz_targets/
    // fleet_link.rs, searches further): half the inputs are good messages with random bytes
    // overwritten, half random lengths of random bytes.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut a = LinkCore::new(LinkParams::new(1, Pose::new(3.0, -0.5, PI)), 11);
    let mut b = LinkCore::new(LinkParams::new(2, Pose::new(3.0, 0.5, PI)), 22);
    let (mut accepted, mut refused) = (0u32, 0u32);
    for i in 0..20_000u64 {
        let now = S + i * 1_000_000;
        b.on_estimate(&estimate(now, 1.0, 0.0, 0.0));
        let mut bytes = b.message(now, 0).unwrap().encode().to_vec();
        if i % 2 == 0 {
            for _ in 0..(1 + next() % 4) {
                let at = (next() % 64) as usize;
                bytes[at] = next() as u8;
            }
        } else {
            bytes = (0..(next() % 80)).map(|_| next() as u8).collect();
        }
        let key = if next() % 8 == 0 { (next() % 4) as u16 } else { 2 };
        match a.receive(key, &bytes, now, 0) {
            Ok(p) => {
                accepted += 1;
                for v in
                    [p.x_m, p.y_m, p.heading_rad, p.pos_bound_m, p.light, p.grad_x, p.grad_y, p.p_xx, p.p_xy, p.p_yy]
                {
                    assert!(v.is_finite(), "{p:?}");
                }
            }
            Err(_) => refused += 1,
        }
    }
    let c = a.counters();
    assert_eq!(u64::from(accepted), c.accepted);
    assert_eq!(u64::from(refused), c.invalid + c.own + c.stale + c.old + c.full + c.unmapped);
    assert!(accepted > 1000 && refused > 10_000, "accepted {accepted}, refused {refused}");
}
