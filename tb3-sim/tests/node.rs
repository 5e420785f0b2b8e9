//! The world loop ([`lightseek_tb3_sim::node::WorldNode`]) in virtual time, through its public API as
//! another crate (the harness) uses it: in-memory byte pipes for the two links, a recording
//! fake for the bus and logs, the clock advanced to each wake the node asks for. Each test
//! simulates seconds in milliseconds.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_bus::payload::GroundTruth;
use lightseek_bus::payload::counters::sim;
use lightseek_bus::payload::fault;
use lightseek_bus::{Health, HealthState};
use lightseek_dxl::table::opencr;
use lightseek_dxl::units::opencr_velocity_command;
use lightseek_emu::FakeSensor;
use lightseek_runtime::Wake;
use lightseek_tb3::{MotorKind, WheelSpeeds};
use lightseek_tb3_sim::faults::FaultPlan;
use lightseek_tb3_sim::link::SerialLink;
use lightseek_tb3_sim::node::{LightSource, WorldNode, WorldPoll, WorldPorts, WorldSettings};
use lightseek_testkit::dxl;

const MS: u64 = 1_000_000;
const S: u64 = 1_000_000_000;
/// An arbitrary host clock at the node's creation: nothing may assume it starts at 0.
const T0: u64 = 7 * S;

/// One end of an in-memory serial line, as a pty behind a symlink is to the simulator.
#[derive(Debug, Default)]
struct Pipe {
    plugged: bool,
    /// A host (sensor-driver, motor-bridge) has the port open.
    host_open: bool,
    /// Bytes the host wrote, not yet read by the simulator.
    to_sim: Vec<u8>,
    /// Bytes the simulator wrote since the test last took them.
    from_sim: Vec<u8>,
    unplugs: u32,
    replugs: u32,
}

impl Pipe {
    fn open() -> Self {
        Self { plugged: true, host_open: true, ..Self::default() }
    }
}

impl SerialLink for Pipe {
    type Error = String;

    fn host_present(&mut self) -> bool {
        self.plugged && self.host_open
    }

    fn discard(&mut self) {
        self.to_sim.clear();
    }

    fn read(&mut self, buf: &mut [u8]) -> Result<usize, String> {
        let n = self.to_sim.len().min(buf.len());
        buf[..n].copy_from_slice(&self.to_sim[..n]);
        self.to_sim.drain(..n);
        Ok(n)
    }

    fn write(&mut self, bytes: &[u8]) -> Result<usize, String> {
        assert!(self.plugged, "written while unplugged");
        self.from_sim.extend_from_slice(bytes);
        Ok(bytes.len())
    }

    fn unplug(&mut self) {
        self.plugged = false;
        // The host's open port is gone with the device.
        self.host_open = false;
        self.unplugs += 1;
    }

    fn replug(&mut self) -> Result<(), String> {
        self.plugged = true;
        self.replugs += 1;
        Ok(())
    }
}

/// Everything the node sends, with the virtual time it was sent at.
#[derive(Debug)]
struct Ports {
    now_ns: u64,
    light: Pipe,
    motor: Pipe,
    truth: Vec<GroundTruth>,
    health: Vec<(u64, Health)>,
    lines_written: Vec<(u32, u64)>,
    commands: Vec<u64>,
    flushes: Vec<u64>,
    keep_alives: Vec<u64>,
}

impl WorldPorts for Ports {
    type Error = String;
    type Light = Pipe;
    type Motor = Pipe;

    fn light(&mut self) -> &mut Pipe {
        &mut self.light
    }

    fn motor(&mut self) -> &mut Pipe {
        &mut self.motor
    }

    fn now_ns(&mut self) -> u64 {
        self.now_ns
    }

    fn send_truth(&mut self, row: &GroundTruth) -> Result<(), String> {
        self.truth.push(*row);
        Ok(())
    }

    fn send_health(&mut self, health: &Health) -> Result<(), String> {
        self.health.push((self.now_ns, *health));
        Ok(())
    }

    fn line_written(&mut self, device_seq: u32, t_ns: u64) -> Result<(), String> {
        self.lines_written.push((device_seq, t_ns));
        Ok(())
    }

    fn command_received(&mut self, t_ns: u64) -> Result<(), String> {
        self.commands.push(t_ns);
        Ok(())
    }

    fn flush_logs(&mut self) -> Result<(), String> {
        self.flushes.push(self.now_ns);
        Ok(())
    }

    fn keep_alive(&mut self) {
        self.keep_alives.push(self.now_ns);
    }
}

/// The node, its ports, and a virtual clock that jumps to each wake.
struct Sim {
    node: WorldNode,
    ports: Ports,
    next_wake: Wake,
    /// Every wake returned, with the time of the poll that returned it.
    wakes: Vec<(u64, Wake)>,
    /// `(t_ns, bytes)` the light link got per poll.
    light_out: Vec<(u64, Vec<u8>)>,
    done: bool,
}

impl Sim {
    fn new(motor: MotorKind, faults: &str, duration_s: Option<f64>) -> Self {
        let scenario = lightseek_tb3_sim::scenario::build("tb3", Some(3), None).unwrap();
        let sensor = FakeSensor::new(scenario.sensor_rate_hz, 0.0, scenario.seed);
        let settings = WorldSettings {
            world: scenario.world,
            motor,
            light: LightSource::Fake(Box::new(sensor)),
            faults: FaultPlan::parse(faults).unwrap(),
            duration_s,
        };
        let node = WorldNode::new(settings, T0).unwrap();
        let ports = Ports {
            now_ns: T0,
            light: Pipe::open(),
            motor: Pipe::open(),
            truth: Vec::new(),
            health: Vec::new(),
            lines_written: Vec::new(),
            commands: Vec::new(),
            flushes: Vec::new(),
            keep_alives: Vec::new(),
        };
        Self { node, ports, next_wake: Wake::at(T0), wakes: Vec::new(), light_out: Vec::new(), done: false }
    }

    /// One poll at `t_ns`.
    fn poll_at(&mut self, t_ns: u64) -> WorldPoll {
        self.ports.now_ns = t_ns;
        let out = self.node.poll(t_ns, &mut self.ports).unwrap();
        match out {
            WorldPoll::Wait(wake) => {
                assert!(wake.at_ns > t_ns, "wake {wake:?} not after the poll at {t_ns}");
                self.next_wake = wake;
                self.wakes.push((t_ns, wake));
            }
            WorldPoll::Done => self.done = true,
        }
        let bytes = std::mem::take(&mut self.ports.light.from_sim);
        if !bytes.is_empty() {
            self.light_out.push((t_ns, bytes));
        }
        out
    }

    /// Polls at every wake up to and including `end_ns` (host-side seconds since T0).
    fn run_until(&mut self, end_s: f64) {
        let end_ns = T0 + (end_s * S as f64).round() as u64;
        while !self.done && self.next_wake.at_ns <= end_ns {
            self.poll_at(self.next_wake.at_ns);
        }
    }

    fn steps(&self) -> u64 {
        self.node.world().steps()
    }

    /// Complete light lines `(t_ns written, line)`, in order.
    fn lines(&self) -> Vec<(u64, String)> {
        let mut out = Vec::new();
        let mut partial = Vec::new();
        for (t, bytes) in &self.light_out {
            for &b in bytes {
                partial.push(b);
                if b == b'\n' {
                    out.push((*t, String::from_utf8_lossy(&partial).trim_end().to_owned()));
                    partial.clear();
                }
            }
        }
        out
    }
}

/// One heartbeat (a new beat) and a forward command of `v_mps`, as the bridge writes them.
fn heartbeat_and_command(sim: &mut Sim, v_mps: f64) {
    let payload = opencr_velocity_command(v_mps, 0.0).unwrap();
    sim.ports.motor.to_sim.extend(dxl::write(opencr::ID, opencr::HEARTBEAT.address, &[1]));
    sim.ports.motor.to_sim.extend(dxl::write(opencr::ID, opencr::CMD_VELOCITY_ADDRESS, &payload));
}

#[test]
fn a_simulated_second_is_a_thousand_steps_on_one_ms_deadlines() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(1.0);
    assert_eq!(sim.steps(), 1000);
    // The first poll (at T0) steps nothing: step k is due at T0 + k ms.
    assert_eq!(sim.wakes.len(), 1001);
    for (i, (t, wake)) in sim.wakes.iter().enumerate() {
        assert_eq!(*t, T0 + i as u64 * MS);
        assert_eq!(*wake, Wake::at_or_input(T0 + (i as u64 + 1) * MS), "poll {i}");
    }
    assert_eq!(sim.node.summary().overruns, 0);
}

#[test]
fn ground_truth_goes_out_every_tenth_step() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(1.0);
    assert_eq!(sim.ports.truth.len(), 100);
    for (i, row) in sim.ports.truth.iter().enumerate() {
        let steps = (i as u64 + 1) * 10;
        assert_eq!(row.t_ns, T0 + steps * MS, "row {i}");
        assert!((row.t_s - steps as f64 * 1e-3).abs() < 1e-9, "row {i}: t_s {}", row.t_s);
    }
}

#[test]
fn a_stall_catches_up_at_most_a_hundred_steps_per_poll_and_restarts_the_deadlines() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(0.01);
    assert_eq!(sim.steps(), 10);
    // The host slept 250 ms past the 11 ms deadline (a stalled machine): an overrun, and the
    // next deadline a period from now instead of a burst of missed ones.
    sim.poll_at(T0 + 261 * MS);
    assert_eq!(sim.steps(), 110, "at most 100 steps in one poll");
    assert_eq!(sim.node.summary().overruns, 1);
    assert_eq!(sim.next_wake, Wake::at_or_input(T0 + 262 * MS));
    sim.run_until(0.263);
    assert_eq!(sim.steps(), 263, "caught up two polls later");
    assert_eq!(sim.node.summary().overruns, 1);
}

/// A host clock that says the iteration's own work ended 3 ms after the poll began.
#[test]
fn an_iteration_ending_more_than_a_period_late_is_an_overrun_and_moves_the_deadline() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(0.005);
    sim.ports.now_ns = T0 + 9 * MS;
    // Poll at 6 ms (due), but the ports' clock reads 9 ms at the iteration's end: past the
    // 7 ms deadline by more than a period.
    let out = sim.node.poll(T0 + 6 * MS, &mut sim.ports).unwrap();
    assert_eq!(out, WorldPoll::Wait(Wake::at_or_input(T0 + 10 * MS)));
    assert_eq!(sim.node.summary().overruns, 1);
}

#[test]
fn health_goes_out_once_a_second_with_the_watchdog_ping_and_the_log_flush() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(3.5);
    let times: Vec<u64> = sim.ports.health.iter().map(|(t, _)| *t).collect();
    assert_eq!(times, [T0, T0 + S, T0 + 2 * S, T0 + 3 * S], "the start-up record, then one a second");
    assert_eq!(sim.ports.keep_alives, [T0 + S, T0 + 2 * S, T0 + 3 * S]);
    assert_eq!(sim.ports.flushes, [T0 + S, T0 + 2 * S, T0 + 3 * S]);
    let (_, h) = sim.ports.health[2];
    assert_eq!(h.state, HealthState::Running.code());
    assert_eq!(h.t_ns, T0 + 2 * S);
    assert_eq!(h.counters[sim::WORLD_STEPS], 2000);
    assert!(h.counters[sim::SENSOR_LINES_SENT] >= 99, "{}", h.counters[sim::SENSOR_LINES_SENT]);
}

#[test]
fn a_motor_instruction_written_between_steps_is_answered_in_the_same_poll() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(0.010);
    assert_eq!(sim.next_wake, Wake::at_or_input(T0 + 11 * MS));
    sim.ports.motor.to_sim.extend(dxl::ping(opencr::ID));
    let out = sim.poll_at(T0 + 10 * MS + 300_000);
    assert_eq!(out, WorldPoll::Wait(Wake::at_or_input(T0 + 11 * MS)), "the step deadline stands");
    assert_eq!(sim.steps(), 10, "no world step between deadlines");
    let replies = dxl::statuses(&std::mem::take(&mut sim.ports.motor.from_sim));
    assert_eq!(replies.len(), 1, "the ping is answered at once");
    assert_eq!(replies[0].id, opencr::ID);
    assert_eq!(replies[0].error, 0);
    assert_eq!(sim.node.motor_stats().packets, 1);

    // A heartbeat (the firmware then takes commands) and a wheel command: both answered,
    // the command's arrival logged at the poll's time, and it drives the world from the
    // next step on.
    heartbeat_and_command(&mut sim, 0.1);
    sim.poll_at(T0 + 10 * MS + 600_000);
    assert_eq!(dxl::statuses(&std::mem::take(&mut sim.ports.motor.from_sim)).len(), 2);
    assert_eq!(sim.ports.commands, [T0 + 10 * MS + 600_000]);
    sim.run_until(0.1);
    let row = sim.ports.truth.last().unwrap();
    assert_eq!(row.t_ns, T0 + 100 * MS);
    assert!((row.cmd_v_mps - 0.1).abs() < 1e-9, "{}", row.cmd_v_mps);
    assert_eq!(row.motor_zeroed, 0);
}

#[test]
fn without_heartbeats_the_opencr_zeroes_the_command_half_a_second_after_it() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(0.100);
    heartbeat_and_command(&mut sim, 0.1);
    sim.poll_at(T0 + 100 * MS + 500_000);
    sim.run_until(1.0);
    let held: Vec<f64> = sim.ports.truth.iter().filter(|r| r.cmd_v_mps != 0.0).map(|r| r.t_s).collect();
    assert_eq!(held.first().copied(), Some(0.11));
    let zeroed = sim.ports.truth.iter().find(|r| r.t_s > 0.11 && r.motor_zeroed == 1).unwrap();
    assert!((zeroed.t_s - 0.61).abs() < 1e-9, "zeroed at {} s", zeroed.t_s);
    assert_eq!(zeroed.cmd_v_mps, 0.0);
    assert!((held.last().copied().unwrap() - 0.60).abs() < 1e-9, "held until {:?}", held.last());
}

#[test]
fn a_disconnect_unplugs_the_light_link_and_no_line_goes_out_until_the_replug() {
    let mut sim = Sim::new(MotorKind::Opencr, "0.5:disconnect:0.7", None);
    sim.run_until(0.499);
    assert_eq!(sim.ports.light.unplugs, 0);
    sim.run_until(1.0);
    assert_eq!(sim.ports.light.unplugs, 1, "unplugged once");
    assert_eq!(sim.ports.light.replugs, 0);
    assert!(!sim.node.light_plugged());
    let (t, h) = sim.ports.health[1];
    assert_eq!(t, T0 + S);
    assert_eq!(h.state, HealthState::Degraded.code(), "unplugged: degraded");
    assert_eq!(h.fault, fault::DEVICE_DISCONNECTED);
    assert_eq!(h.counters[sim::FAULTS_INJECTED], 1);

    sim.run_until(1.2);
    assert_eq!(sim.ports.light.replugs, 0, "the fault lasts until world time 1.2 s");
    // The sensor-driver retries its open until the port is back.
    sim.ports.light.host_open = true;
    sim.run_until(1.201);
    assert_eq!(sim.ports.light.replugs, 1, "replugged when the fault ends");
    assert!(sim.node.light_plugged());
    sim.run_until(2.0);

    let lines = sim.lines();
    let before: Vec<_> = lines.iter().filter(|(t, _)| *t < T0 + 500 * MS).collect();
    let during: Vec<_> = lines.iter().filter(|(t, _)| (T0 + 500 * MS..T0 + 1200 * MS).contains(t)).collect();
    let after: Vec<_> = lines.iter().filter(|(t, _)| *t >= T0 + 1200 * MS).collect();
    assert!(during.is_empty(), "lines while unplugged: {during:?}");
    // 50 Hz from t = 0 until the unplug at 0.5 s, after the boot banner.
    assert_eq!(before.len(), 1 + 25, "{before:?}");
    assert!(before.iter().skip(1).all(|(_, l)| l.starts_with("$LUX,")), "{before:?}");
    // The replug boots the sensor: its banner first, then lines from seq 0.
    let (t_banner, banner) = after[0];
    assert_eq!(*t_banner, T0 + 1201 * MS, "the step from world time 1.2 s, due at 1.201 s");
    assert_eq!(banner, &before[0].1, "the boot banner again");
    assert!(after[1].1.starts_with("$LUX,0,"), "{:?}", &after[..3]);
    assert!(after.len() > 30, "lines resume at 50 Hz: {}", after.len());

    let (t, h) = sim.ports.health[2];
    assert_eq!(t, T0 + 2 * S);
    assert_eq!(h.state, HealthState::Running.code(), "plugged again: running");
}

#[test]
fn the_duration_ends_the_run_and_stop_sends_the_last_health() {
    let mut sim = Sim::new(MotorKind::Xl430, "", Some(0.25));
    sim.run_until(1.0);
    assert!(sim.done);
    assert_eq!(sim.steps(), 250);
    assert_eq!(sim.wakes.last().unwrap().1, Wake::at_or_input(T0 + 250 * MS));
    assert_eq!(sim.node.poll(T0 + 251 * MS, &mut sim.ports).unwrap(), WorldPoll::Done, "stays done");
    sim.ports.now_ns = T0 + 252 * MS;
    let summary = sim.node.stop(T0 + 252 * MS, &mut sim.ports).unwrap();
    assert_eq!(summary.counters.world_steps, 250);
    let (_, last) = sim.ports.health.last().unwrap();
    assert_eq!(last.state, HealthState::Stopping.code());
    assert_eq!(last.t_ns, T0 + 252 * MS);
    assert_eq!(sim.ports.flushes.last(), Some(&(T0 + 252 * MS)));
}

#[test]
fn a_stop_request_ends_the_run_after_the_next_step() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    sim.run_until(0.02);
    sim.node.request_stop();
    // Between steps the motor host is still served; the step at the deadline is the last.
    assert!(matches!(sim.poll_at(T0 + 20 * MS + 500_000), WorldPoll::Wait(_)));
    assert_eq!(sim.poll_at(T0 + 21 * MS), WorldPoll::Done);
    assert_eq!(sim.steps(), 21);
}

#[test]
fn motor_command_is_what_the_device_applies_and_zero_once_its_watchdog_trips() {
    let mut sim = Sim::new(MotorKind::Opencr, "", None);
    assert_eq!(sim.node.motor_command(), WheelSpeeds::default(), "nothing commanded yet");
    sim.run_until(0.100);
    heartbeat_and_command(&mut sim, 0.1);
    sim.poll_at(T0 + 100 * MS + 500_000);
    let w = sim.node.motor_command();
    // 0.1 m/s on a 0.033 m wheel, through the firmware's raw units (truncated toward zero).
    assert!((w.left_radps - 0.1 / 0.033).abs() < 0.05 && w.left_radps == w.right_radps, "{w:?}");
    assert!(!sim.node.motor_truth().zeroed);
    sim.run_until(1.0);
    assert_eq!(sim.node.motor_command(), WheelSpeeds::default());
    assert!(sim.node.motor_truth().zeroed);
}
