//! The daemon's own per-tick path without a bus or a clock: DaemonLoop::step gives exactly
//! what the control tick gives for the same inputs, keeps the newest inputs between ticks,
//! and the schedule counts overruns as the loop always did.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_bus::payload::counters::daemon as d;
use lightseek_bus::{CommandFlags, HealthState, LightSample, TelemetryFlags, WheelState};
use lightseek_control::{Control, LightReading, WheelReading};
use lightseek_daemon::{DaemonConfig, DaemonLoop, Schedule};

const PERIOD_NS: u64 = 10_000_000;

fn sample(seq: u64, t_ns: u64, value: f64) -> LightSample {
    let mut s = LightSample::zeroed();
    s.seq = seq;
    s.t_read_ns = t_ns;
    s.value = value;
    s
}

#[test]
fn step_is_the_control_tick_with_the_inputs_since_the_last_tick() {
    let cfg = DaemonConfig::default().validate().unwrap();
    let t0 = 1_000_000_000;
    let mut daemon = DaemonLoop::new(&cfg, t0);
    let mut control = Control::new(cfg.controller(), t0);
    let mut wheels = None;
    let mut moved = false;
    for k in 1..=3000_u64 {
        let now = t0 + k * PERIOD_NS;
        // A sample every other tick with a 1 s gap, a wheel state every third tick.
        let new_light = (k % 2 == 0 && !(1000..1100).contains(&k))
            .then(|| sample(k / 2, now - 3_000_000, 100.0 + 20.0 * (k as f64 * 0.007).sin()));
        let new_wheels = k.is_multiple_of(3).then(|| {
            let mut w = WheelState::zeroed();
            w.seq = k / 3;
            w.left_ticks = (k * 3) as i32;
            w.right_ticks = (k * 5) as i32;
            w
        });
        wheels = new_wheels.or(wheels);
        let new_light: Vec<_> = new_light.into_iter().collect();
        let a = daemon.step(now, &new_light, new_wheels);
        let mut b =
            control.tick(now, new_light.iter().map(LightReading::from), wheels.as_ref().map(WheelReading::from), &[]);
        // What the tick was handed is the daemon's to record (for replay), not the controller's.
        b.telemetry.set_tick_inputs(now, control.t0_ns(), &new_light, wheels.as_ref());
        assert_eq!(bits(&a.command), bits(&b.command), "tick {k}");
        assert_eq!(bits(&a.telemetry), bits(&b.telemetry), "tick {k}");
        moved |= !a.command.is_zero_speed();
    }
    assert!(moved);
    assert_eq!(daemon.control().counters(), control.counters());
}

/// Debug prints each f64 in its shortest round-trip form (and -0.0 as such), so equal text
/// means bit-identical fields.
fn bits<T: std::fmt::Debug>(v: &T) -> String {
    format!("{v:?}")
}

#[test]
fn stale_input_degrades_health_and_fresh_input_restores_it() {
    let cfg = DaemonConfig::default().validate().unwrap();
    let mut daemon = DaemonLoop::new(&cfg, 0);
    let out = daemon.step(PERIOD_NS, &[], None);
    assert!(out.command.flags.contains(CommandFlags::STALE_INPUT));
    assert!(daemon.is_stale());
    assert_eq!(daemon.health(1, PERIOD_NS).state, HealthState::Degraded.code());
    let mut seq = 0;
    for k in 2..=50_u64 {
        let now = k * PERIOD_NS;
        let s = k.is_multiple_of(2).then(|| {
            seq += 1;
            sample(seq, now, 100.0 + k as f64)
        });
        daemon.step(now, s.as_slice(), None);
    }
    assert!(!daemon.is_stale());
    let h = daemon.health(50, 50 * PERIOD_NS);
    assert_eq!(h.state, HealthState::Running.code());
    assert_eq!(h.counters[d::TICKS], 50);
    assert_eq!(h.counters[d::SAMPLES_RECEIVED], 25);
    assert_eq!(h.counters[d::COMMANDS_PUBLISHED], 50);
    assert_eq!(h.counters[d::STALE_TICKS], 1);
    // Nothing new for 100 ms: the kept sample ages out after 60 ms.
    for k in 51..=60_u64 {
        daemon.step(k * PERIOD_NS, &[], None);
    }
    assert!(daemon.is_stale());
}

#[test]
fn timing_goes_into_telemetry_and_health() {
    let cfg = DaemonConfig::default().validate().unwrap();
    let mut daemon = DaemonLoop::new(&cfg, 0);
    let mut out = daemon.step(PERIOD_NS, &[], None);
    daemon.account(&mut out.telemetry, 0, 0, 20_000);
    assert!(!out.telemetry.flags.contains(TelemetryFlags::OVERRUN));
    assert_eq!(out.telemetry.tick_cost_ns, 20_000);
    let mut out = daemon.step(2 * PERIOD_NS, &[], None);
    daemon.account(&mut out.telemetry, 3, 3, 5_000);
    assert!(out.telemetry.flags.contains(TelemetryFlags::OVERRUN));
    assert_eq!(out.telemetry.overruns, 3);
    let h = daemon.health(2, 2 * PERIOD_NS);
    assert_eq!(h.counters[d::OVERRUNS], 3);
    assert_eq!(h.counters[d::MAX_TICK_COST_NS], 20_000);
    assert_eq!(daemon.max_cost_ns(), 20_000);
}

#[test]
fn schedule_counts_whole_missed_periods_and_restarts_from_now() {
    let mut s = Schedule::new(PERIOD_NS, 0);
    assert_eq!(s.next_deadline(), PERIOD_NS);
    // Woke a little late: no overrun.
    assert_eq!(s.woke(PERIOD_NS + 9_000_000), 0);
    assert_eq!(s.next_deadline(), 2 * PERIOD_NS);
    // Woke 2.5 periods late: two whole periods missed, the next deadline follows now.
    assert_eq!(s.woke(2 * PERIOD_NS + 25_000_000), 2);
    assert_eq!(s.overruns(), 2);
    assert_eq!(s.next_deadline(), 5 * PERIOD_NS);
    assert_eq!(s.woke(5 * PERIOD_NS), 0);
    assert_eq!(s.period_ns(), PERIOD_NS);
}
