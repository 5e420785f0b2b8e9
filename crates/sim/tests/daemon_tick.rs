//! Issue 11, deliver 1: the offline simulator and the daemon run the same tick. A scenario is
//! simulated while every tick's inputs (as bus payloads) and command are recorded; the inputs
//! are then fed, tick by tick, to the daemon's own per-tick code path
//! ([`lightseek_daemon::DaemonLoop::step`], no bus, no clock) and every command and telemetry field
//! must be bit-identical. Run: `cargo test -p lightseek-sim --test daemon_tick`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lightseek_core::Design;
use lightseek_daemon::{DaemonConfig, DaemonLoop};
use lightseek_msg::{CommandFlags, EscTelemetry, TelemetryFlags, WheelCommand};
use lightseek_sim::{Preset, RunOptions, TickRecord, run_with};

/// Every field of a command, floats as their bits.
/// A [`TickRecord`] kept past the callback.
struct Recorded {
    now_ns: u64,
    light: Vec<lightseek_msg::LightSample>,
    wheels: Option<lightseek_msg::WheelState>,
    output: lightseek_control::TickOutput,
}

fn command_bits(c: &WheelCommand) -> [u64; 8] {
    [
        c.seq,
        c.t_sample_ns,
        c.t_tick_ns,
        c.left_radps.to_bits(),
        c.right_radps.to_bits(),
        c.linear_mps.to_bits(),
        c.angular_radps.to_bits(),
        u64::from(c.flags.bits()),
    ]
}

/// The telemetry fields the tick fills (timing is stamped by the publisher), floats as bits.
fn telemetry_bits(t: &EscTelemetry) -> [u64; 16] {
    [
        t.tick,
        t.t_sample_ns,
        t.f.to_bits(),
        t.fx.to_bits(),
        t.fy.to_bits(),
        t.a_x.to_bits(),
        t.a_y.to_bits(),
        t.grad_x.to_bits(),
        t.grad_y.to_bits(),
        t.j_x.to_bits(),
        t.j_y.to_bits(),
        t.ux_mps.to_bits(),
        t.uy_mps.to_bits(),
        t.theta_rad.to_bits(),
        u64::from(t.filter_resets),
        u64::from(t.flags.bits()),
    ]
}

/// How the daemon gets its controller.
enum DaemonController {
    /// `preset = "<name>"`, loaded by the daemon itself (a shipped, unmodified preset).
    Named,
    /// The preset's `[controller]` inline (a preset modified by the test has no name to load).
    Inline,
}

/// Simulates `preset` with `design`, replays it through the daemon; returns (ticks, stale
/// ticks, ticks that reported the source found).
fn same_commands(preset: &Preset, design: Design, how: DaemonController) -> (usize, usize, usize) {
    let mut records: Vec<Recorded> = Vec::new();
    let opts = RunOptions { design: Some(design), ..RunOptions::default() };
    run_with(preset, &opts, |r: &TickRecord<'_>| {
        records.push(Recorded { now_ns: r.now_ns, light: r.light.to_vec(), wheels: r.wheels, output: r.output });
    })
    .unwrap();

    // The daemon's config for the same controller, at the preset's rate.
    let (name, controller) = match how {
        DaemonController::Named => (Some(preset.name.clone()), None),
        DaemonController::Inline => (None, Some(preset.controller.clone())),
    };
    let cfg = DaemonConfig {
        preset: name,
        controller,
        design: Some(design),
        rate_hz: None, // the controller's dt_s is the loop period
        ..DaemonConfig::default()
    }
    .validate()
    .unwrap();
    let mut daemon = DaemonLoop::new(&cfg, 0);

    let (mut stale, mut found) = (0, 0);
    for (i, r) in records.iter().enumerate() {
        // What the bus delivered since the previous tick: every sample, oldest first.
        let out = daemon.step(r.now_ns, &r.light, r.wheels);
        assert_eq!(
            command_bits(&out.command),
            command_bits(&r.output.command),
            "{} / {design}: command of tick {i} at {} ns differs:\n daemon {:?}\n sim    {:?}",
            preset.name,
            r.now_ns,
            out.command,
            r.output.command
        );
        assert_eq!(
            telemetry_bits(&out.telemetry),
            telemetry_bits(&r.output.telemetry),
            "{} / {design}: telemetry of tick {i} differs",
            preset.name
        );
        assert_eq!(out.planar.ux_mps.to_bits(), r.output.planar.ux_mps.to_bits());
        assert_eq!(out.planar.uy_mps.to_bits(), r.output.planar.uy_mps.to_bits());
        if out.command.flags.contains(CommandFlags::STALE_INPUT) {
            stale += 1;
        }
        if out.telemetry.flags.contains(TelemetryFlags::SOURCE_FOUND) {
            found += 1;
        }
    }
    (records.len(), stale, found)
}

#[test]
fn tb3_presets_give_bit_identical_commands_in_the_simulator_and_the_daemon() {
    for name in ["tb3", "tb3-moving"] {
        let p = Preset::load(name).unwrap();
        for design in [Design::Homing, Design::Gekf, Design::Classic] {
            let (ticks, _, _) = same_commands(&p, design, DaemonController::Named);
            assert_eq!(ticks as f64, (p.duration_s / p.controller.dt_s).round(), "{name}");
        }
    }
}

#[test]
fn a_saturating_sensor_freezes_and_both_stop_the_robot_alike() {
    let mut p = Preset::load("tb3").unwrap();
    // Near the lamp (1000 lx peak) the reading clips at 300 lx and stops changing: frozen. A
    // frozen sensor must never look like a found lamp (the gradient it "measures" is zero).
    p.world.sensor.max_value = Some(300.0);
    let (ticks, stale, found) = same_commands(&p, Design::Homing, DaemonController::Inline);
    assert!(stale > 100 && stale < ticks, "the frozen rule must have stopped the robot: {stale} of {ticks}");
    assert_eq!(found, 0, "a clipped, frozen reading reported the source found");
}

#[test]
fn a_sensor_slower_than_the_timeout_goes_stale_and_back_alike() {
    let mut p = Preset::load("tb3").unwrap();
    // Samples every 80 ms against a 60 ms timeout: stale between samples, a filter reset each
    // time input comes back.
    p.world.sensor.period_s = 0.08;
    p.world.sensor.latency_s = 0.005;
    let (ticks, stale, _) = same_commands(&p, Design::Gekf, DaemonController::Inline);
    assert!(stale > ticks / 10 && stale < ticks, "stale {stale} of {ticks}");
}
