//! The node in virtual time: an emulated OpenCR behind an in-memory transport, a scripted
//! bus, and a driver that jumps the clock from one wake to the next (or to the next input,
//! where the wake allows it). Every test takes milliseconds.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::io;
use std::rc::Rc;
use std::time::Duration;

use lightseek_bus::payload::counters::motor_bridge as slot;
use lightseek_bus::payload::fault;
use lightseek_bus::{Battery, EventSummary, Health, WheelCommand, WheelState, WheelStateFlags};
use lightseek_dxl::Instruction;
use lightseek_dxl::table::opencr;
use lightseek_emu::{FakeOpencr, MotorBus, MotorFaults};

use super::*;
use crate::config::Config;
use crate::transport::mem::{Clock, MemTransport};

const MS: u64 = 1_000_000;
const S: u64 = 1_000_000_000;

/// One instruction the device received.
#[derive(Debug, Clone)]
struct Rx {
    t_ns: u64,
    instruction: Instruction,
    params: Vec<u8>,
}

impl Rx {
    /// `(address, data)` of a Write.
    fn write(&self) -> Option<(u16, &[u8])> {
        match self.params.as_slice() {
            [lo, hi, data @ ..] if self.instruction == Instruction::WRITE => {
                Some((u16::from_le_bytes([*lo, *hi]), data))
            }
            _ => None,
        }
    }

    /// The linear speed (raw, 0.01 m/s) of a velocity Write.
    fn velocity(&self) -> Option<i32> {
        match self.write()? {
            (opencr::CMD_VELOCITY_ADDRESS, [a, b, c, d, ..]) => Some(i32::from_le_bytes([*a, *b, *c, *d])),
            _ => None,
        }
    }

    fn is_model_read(&self) -> bool {
        self.instruction == Instruction::READ && self.params.first() == Some(&0)
    }
}

/// The OpenCR at the far end of every transport the node opens.
struct Device {
    bus: MotorBus<FakeOpencr>,
    faults: MotorFaults,
    unplugged: bool,
    log: Vec<Rx>,
}

type Shared = Rc<RefCell<Device>>;

/// The in-memory transport to the emulated board; a hung-up tty while unplugged.
struct Wire {
    mem: MemTransport,
    device: Shared,
}

impl Wire {
    fn check(&self) -> io::Result<()> {
        if self.device.borrow().unplugged { Err(io::ErrorKind::BrokenPipe.into()) } else { Ok(()) }
    }
}

impl Transport for Wire {
    fn now_ns(&self) -> u64 {
        self.mem.now_ns()
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.check()?;
        self.mem.write_all(bytes)
    }

    fn read_timeout(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.check()?;
        self.mem.read_timeout(buf, timeout)
    }

    fn discard_input(&mut self) -> io::Result<()> {
        self.check()?;
        self.mem.discard_input()
    }
}

/// Something the bus or the host delivers at a time.
#[derive(Debug, Clone, Copy)]
enum Input {
    /// The daemon publishes a command with these wheel speeds (its stamp: the time).
    Command(f64, f64),
    /// The daemon's publisher leaves.
    Gone,
    /// SIGTERM (ends a wait, as the signal does).
    Stop,
}

/// The scripted bus, host clock and systemd.
struct Ports {
    clock: Clock,
    device: Shared,
    schedule: VecDeque<(u64, Input)>,
    waiting: Vec<WheelCommand>,
    events: EventSummary,
    seq: u64,
    stop: bool,
    /// Dead nodes the next scan finds (their "dead" event follows).
    dead_on_scan: u64,
    scans: Vec<u64>,
    opens: Vec<u64>,
    states: Vec<WheelState>,
    health: Vec<Health>,
    ready: u32,
    keep_alives: u32,
    /// The host publishes the battery ([`BridgePorts::battery_wanted`]).
    battery_wanted: bool,
    /// Every battery send fails (a broken battery topic).
    battery_send_fails: bool,
    batteries: Vec<Battery>,
}

impl Ports {
    /// Moves what is due by `now_ns` onto the bus.
    fn deliver(&mut self, now_ns: u64) {
        while let Some(&(t, input)) = self.schedule.front().filter(|(t, _)| *t <= now_ns) {
            self.schedule.pop_front();
            match input {
                Input::Command(left, right) => {
                    self.seq += 1;
                    self.waiting.push(command(self.seq, t, left, right));
                    self.events.samples_sent += 1;
                }
                Input::Gone => self.events.publisher_disconnected += 1,
                Input::Stop => self.stop = true,
            }
        }
    }
}

fn command(seq: u64, t_ns: u64, left: f64, right: f64) -> WheelCommand {
    let r = 0.033;
    WheelCommand {
        seq,
        t_ns,
        left_radps: left,
        right_radps: right,
        linear_mps: r * (left + right) / 2.0,
        angular_radps: r * (right - left) / 0.160,
        ..WheelCommand::zeroed()
    }
}

impl BridgePorts for Ports {
    type Transport = Wire;
    type Error = String;

    fn stop_requested(&mut self) -> bool {
        self.stop
    }

    fn take_command_events(&mut self) -> Result<EventSummary, String> {
        Ok(std::mem::take(&mut self.events))
    }

    fn receive_latest_command(&mut self) -> Result<Option<WheelCommand>, String> {
        let newest = self.waiting.pop();
        self.waiting.clear();
        Ok(newest)
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        self.scans.push(self.clock.get());
        let dead = std::mem::take(&mut self.dead_on_scan);
        if dead > 0 {
            self.events.publisher_dead += 1;
        }
        dead
    }

    fn send_state(&mut self, state: WheelState) -> Result<(), String> {
        self.states.push(state);
        Ok(())
    }

    fn send_health(&mut self, health: Health) -> Result<(), String> {
        self.health.push(health);
        Ok(())
    }

    fn battery_wanted(&mut self) -> bool {
        self.battery_wanted
    }

    fn send_battery(&mut self, battery: Battery) -> Result<(), String> {
        if self.battery_send_fails {
            return Err("battery topic broken".to_owned());
        }
        self.batteries.push(battery);
        Ok(())
    }

    fn open_transport(&mut self) -> Result<Wire, String> {
        self.opens.push(self.clock.get());
        if self.device.borrow().unplugged {
            return Err("no such device".to_owned());
        }
        let device = Rc::clone(&self.device);
        let responder = Box::new(move |bytes: &[u8], now_ns: u64| {
            let mut out = Vec::new();
            let mut d = device.borrow_mut();
            let Device { bus, faults, log, .. } = &mut *d;
            let result = bus.receive(bytes, now_ns, *faults, |x| {
                log.push(Rx { t_ns: now_ns, instruction: x.packet.instruction, params: x.packet.params.to_vec() });
                out.extend_from_slice(x.reply);
            });
            if let Err(e) = result {
                panic!("the emulated board refused an instruction: {e}");
            }
            out
        });
        Ok(Wire { mem: MemTransport::with_clock(responder, Rc::clone(&self.clock)), device: Rc::clone(&self.device) })
    }

    fn now_ns(&mut self) -> u64 {
        self.clock.get()
    }

    fn ready(&mut self) {
        self.ready += 1;
    }

    fn keep_alive(&mut self) {
        self.keep_alives += 1;
    }
}

/// The node, its ports, and the wake it last asked for.
struct Sim {
    node: BridgeNode<Wire>,
    ports: Ports,
    wake: Option<Wake>,
    /// Every wake asked for, with the poll's time.
    wakes: Vec<(u64, Wake)>,
}

fn settings() -> Settings {
    match Config::default().validate() {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

impl Sim {
    fn new(schedule: &[(u64, Input)]) -> Self {
        Self::with(settings(), schedule)
    }

    fn with(settings: Settings, schedule: &[(u64, Input)]) -> Self {
        let board = match FakeOpencr::new(0) {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        };
        let device = Rc::new(RefCell::new(Device {
            bus: MotorBus::new(board),
            faults: MotorFaults::NONE,
            unplugged: false,
            log: Vec::new(),
        }));
        let ports = Ports {
            clock: Clock::default(),
            device,
            schedule: schedule.iter().copied().collect(),
            waiting: Vec::new(),
            events: EventSummary::default(),
            seq: 0,
            stop: false,
            dead_on_scan: 0,
            scans: Vec::new(),
            opens: Vec::new(),
            states: Vec::new(),
            health: Vec::new(),
            ready: 0,
            keep_alives: 0,
            battery_wanted: false,
            battery_send_fails: false,
            batteries: Vec::new(),
        };
        Self { node: BridgeNode::new(&settings, 0), ports, wake: None, wakes: Vec::new() }
    }

    fn now(&self) -> u64 {
        self.ports.clock.get()
    }

    /// Polls at every wake up to and including `end_ns`; returns a step that ends the loop.
    fn run_until(&mut self, end_ns: u64) -> Option<Step> {
        for _ in 0..10_000_000 {
            let now = self.now();
            if let Some(w) = self.wake {
                let mut next = w.at_ns.max(now);
                if w.on_input
                    && let Some(&(t, _)) = self.ports.schedule.front()
                {
                    next = next.min(t.max(now));
                }
                if next > end_ns {
                    self.ports.clock.set(end_ns.max(now));
                    return None;
                }
                self.ports.clock.set(next);
            }
            let now = self.now();
            self.ports.deliver(now);
            match self.node.poll(now, &mut self.ports) {
                Step::Wake(w) => {
                    self.wakes.push((now, w));
                    self.wake = Some(w);
                }
                other => return Some(other),
            }
        }
        panic!("the node never waited");
    }

    fn log(&self) -> Vec<Rx> {
        self.ports.device.borrow().log.clone()
    }

    /// Velocity writes after `from_ns`: (time, raw linear speed).
    fn velocities(&self, from_ns: u64) -> Vec<(u64, i32)> {
        self.log().iter().filter(|r| r.t_ns >= from_ns).filter_map(|r| r.velocity().map(|v| (r.t_ns, v))).collect()
    }

    fn state_times(&self, from_ns: u64, to_ns: u64) -> Vec<u64> {
        self.ports.states.iter().map(|s| s.t_ns).filter(|t| (from_ns..=to_ns).contains(t)).collect()
    }
}

fn gaps(times: &[u64]) -> Vec<u64> {
    times.windows(2).map(|w| w[1] - w[0]).collect()
}

#[test]
fn startup_checks_the_device_then_cycles_every_period_without_commands() {
    let mut sim = Sim::new(&[]);
    assert_eq!(sim.run_until(S), None);
    assert_eq!((sim.ports.ready, sim.ports.opens.as_slice()), (1, &[0][..]));
    assert_eq!(sim.ports.health[0].state, HealthState::Starting.code());
    // The first cycle at once, then one every 20 ms: 51 in the first second, all zero.
    let times = sim.state_times(0, S);
    assert_eq!(times.len(), 51);
    assert!(gaps(&times).iter().all(|g| *g == 20 * MS), "{times:?}");
    assert!(sim.ports.states.iter().all(|s| s.flags.contains(WheelStateFlags::WATCHDOG_ZEROED)));
    assert_eq!(sim.ports.keep_alives, 51, "every cycle was healthy");
    // After the cycle at 0: poll again at once, then wait for a command until the next cycle.
    assert_eq!(sim.wakes[..3], [(0, Wake::at(0)), (0, Wake::at(0)), (0, Wake::at_or_input(20 * MS))]);
    // Health: Starting, then on the status change, then once a second.
    let health: Vec<(u64, u32)> = sim.ports.health.iter().map(|h| (h.t_ns, h.fault)).collect();
    assert_eq!(health, [(0, fault::NONE), (0, fault::INPUT_STALE), (S, fault::INPUT_STALE)]);
}

#[test]
fn a_new_command_is_written_at_once_and_the_watchdog_zeroes_it_after_cmd_timeout() {
    let mut sim = Sim::new(&[(1_005 * MS, Input::Command(2.0, 2.0))]);
    assert_eq!(sim.run_until(1_500 * MS), None);
    let v = sim.velocities(1_001 * MS);
    // Written when it arrived (not on the 20 ms grid), re-sent every 20 ms while fresh.
    assert_eq!(v[0], (1_005 * MS, 7), "0.066 m/s");
    let first_zero = v.iter().find(|(_, raw)| *raw == 0).map(|(t, _)| *t);
    // Fresh at 1.205 s (exactly the 200 ms timeout), zero at the next cycle, 1.225 s.
    assert_eq!(first_zero, Some(1_225 * MS));
    assert!(v.iter().filter(|(t, _)| *t < 1_225 * MS).all(|(_, raw)| *raw == 7));
    let zeroed = |t: u64| {
        sim.ports.states.iter().find(|s| s.t_ns == t).map(|s| s.flags.contains(WheelStateFlags::WATCHDOG_ZEROED))
    };
    assert_eq!((zeroed(1_205 * MS), zeroed(1_225 * MS)), (Some(false), Some(true)));
    assert_eq!(sim.node.counters()[slot::WATCHDOG_ZEROINGS], 1);
    assert_eq!(sim.node.counters()[slot::COMMANDS_APPLIED], 1);
    let state = sim.ports.states.iter().find(|s| s.t_ns == 1_045 * MS).map(|s| (s.cmd_seq_applied, s.t_cmd_written_ns));
    assert_eq!(state, Some((1, 1_005 * MS)), "a re-send keeps the first write time");
}

#[test]
fn a_departed_publisher_zeroes_the_wheels_at_once() {
    let mut sim = Sim::new(&[(1_005 * MS, Input::Command(2.0, 2.0)), (1_050 * MS, Input::Gone)]);
    assert_eq!(sim.run_until(1_100 * MS), None);
    let v = sim.velocities(1_001 * MS);
    let first_zero = v.iter().find(|(_, raw)| *raw == 0).map(|(t, _)| *t);
    assert_eq!(first_zero, Some(1_050 * MS), "the wait for a command ended with the event");
    assert_eq!(sim.wakes.iter().find(|(t, _)| *t == 1_045 * MS).map(|w| w.1), Some(Wake::at(1_045 * MS)));
    let s = sim.ports.states.iter().find(|s| s.t_ns == 1_050 * MS);
    assert!(s.is_some_and(|s| s.flags.contains(WheelStateFlags::WATCHDOG_ZEROED)), "{s:?}");
}

#[test]
fn a_command_flood_gets_a_cycle_every_min_cycle_ns_and_no_closer() {
    // A runaway publisher: a command every 0.5 ms for 100 ms.
    let flood: Vec<(u64, Input)> = (0..=200).map(|k| (S + k * MS / 2, Input::Command(1.0, 1.0))).collect();
    let mut sim = Sim::new(&flood);
    assert_eq!(sim.run_until(1_100 * MS), None);
    let times = sim.state_times(S, 1_100 * MS);
    assert_eq!(times.len(), 51, "1.000, 1.002, ... 1.100 s");
    assert!(gaps(&times).iter().all(|g| *g == MIN_CYCLE_NS), "{:?}", gaps(&times));
    // A command held back is still the newest when its cycle comes.
    assert_eq!(sim.ports.states.last().map(|s| s.cmd_seq_applied), Some(201));
}

#[test]
fn a_cycle_comes_at_least_every_period_even_between_rare_commands() {
    let mut sim = Sim::new(&[(1_010 * MS, Input::Command(1.0, 1.0)), (1_100 * MS, Input::Command(1.0, 1.0))]);
    assert_eq!(sim.run_until(1_200 * MS), None);
    let times = sim.state_times(S, 1_200 * MS);
    assert!(gaps(&times).iter().all(|g| *g <= 20 * MS), "{times:?}");
    assert!(times.contains(&(1_010 * MS)) && times.contains(&(1_100 * MS)), "{times:?}");
    assert_eq!(&times[..3], &[1_000 * MS, 1_010 * MS, 1_030 * MS], "the grid restarts from a command's cycle");
}

#[test]
fn an_unplugged_device_is_reopened_with_backoff_doubling_from_100_ms_to_2_s() {
    let mut sim = Sim::new(&[]);
    assert_eq!(sim.run_until(S), None);
    sim.ports.device.borrow_mut().unplugged = true;
    assert_eq!(sim.run_until(11 * S), None);
    assert!(sim.node.is_reconnecting());
    // The cycle at 1.02 s hits the hung-up port and closes it; the next cycle (1.04 s) tries
    // to reopen, then each retry waits twice as long, capped at 2 s.
    let opens: Vec<u64> = sim.ports.opens[1..].to_vec();
    let ms = |v: &[u64]| v.iter().map(|t| t / MS).collect::<Vec<_>>();
    assert_eq!(ms(&opens), [1_040, 1_140, 1_340, 1_740, 2_540, 4_140, 6_140, 8_140, 10_140]);
    assert_eq!(ms(&gaps(&opens)), [100, 200, 400, 800, 1_600, 2_000, 2_000, 2_000]);
    let down = sim.ports.states.iter().filter(|s| s.t_ns >= 1_020 * MS);
    assert!(down.clone().all(|s| s.flags.contains(WheelStateFlags::DEVICE_ERROR)));
    assert_eq!(down.count(), 500, "still a WheelState every 20 ms");
    assert_eq!(sim.ports.health.last().map(|h| h.fault), Some(fault::DEVICE_DISCONNECTED));
    // Plugged back: the next attempt (12.14 s) reconnects, zero first.
    sim.ports.device.borrow_mut().unplugged = false;
    let before = sim.log().len();
    assert_eq!(sim.run_until(12_500 * MS), None);
    assert_eq!(sim.ports.opens.last(), Some(&(12_140 * MS)));
    assert!(!sim.node.is_reconnecting());
    assert_eq!(sim.node.counters()[slot::RECONNECTS], 1);
    assert_eq!(sim.log()[before].velocity(), Some(0), "the zero goes out before anything else");
    let last = sim.ports.states.last().map(|s| s.flags);
    assert!(last.is_some_and(|f| !f.contains(WheelStateFlags::DEVICE_ERROR)), "{last:?}");
}

#[test]
fn a_silent_device_is_closed_after_25_failed_cycles() {
    let mut sim = Sim::new(&[]);
    assert_eq!(sim.run_until(S), None);
    sim.ports.device.borrow_mut().faults = MotorFaults::SILENT;
    assert_eq!(sim.run_until(1_700 * MS), None);
    // Each failed cycle waits out the 20 ms reply timeout on its write, so they run back to
    // back from 1.02 s and are stamped at their end; the 25th (1.50 to 1.52 s) closes the port.
    let times = sim.state_times(1_001 * MS, 1_520 * MS);
    assert_eq!((times.len(), times.first(), times.last()), (25, Some(&(1_040 * MS)), Some(&(1_520 * MS))));
    // The reopen at once (1.52 s) waits out two more timeouts (the zero, the model read);
    // the next comes 100 ms after that attempt began.
    assert_eq!(&sim.ports.opens[1..], &[1_520 * MS, 1_620 * MS]);
    assert_eq!(sim.node.counters()[slot::TIMEOUTS], 25 + 2 + 2);
    assert_eq!(sim.ports.health.last().map(|h| h.fault), Some(fault::DEVICE_DISCONNECTED));
}

#[test]
fn startup_gives_up_after_five_device_checks_100_ms_apart() {
    let mut sim = Sim::new(&[]);
    sim.ports.device.borrow_mut().faults = MotorFaults::SILENT;
    assert_eq!(sim.run_until(10 * S), Some(Step::Failed(Exit::Device)));
    // Each check waits its 20 ms reply timeout, then 100 ms: 5 checks, over at 0.50 s.
    let checks: Vec<u64> = sim.log().iter().filter(|r| r.is_model_read()).map(|r| r.t_ns / MS).collect();
    assert_eq!(checks, [0, 120, 240, 360, 480]);
    assert_eq!(sim.now(), 500 * MS);
    assert_eq!((sim.ports.ready, sim.ports.opens.len(), sim.ports.states.len()), (0, 1, 0));
    // Nothing to stop: the device never came up.
    let before = sim.log().len();
    sim.node.stop(&mut sim.ports);
    assert_eq!((sim.log().len(), sim.ports.health.len()), (before, 1));
}

#[test]
fn a_wrong_model_gives_up_at_the_first_check() {
    let mut sim = Sim::new(&[]);
    let set = sim.ports.device.borrow_mut().bus.device_mut().table_mut().set_u16(opencr::MODEL_NUMBER.address, 0x1234);
    assert!(set.is_ok());
    assert_eq!(sim.run_until(S), Some(Step::Failed(Exit::Device)));
    assert_eq!((sim.now(), sim.log().len()), (0, 1), "one model read, no torque");
}

#[test]
fn a_port_that_cannot_be_opened_fails_at_once() {
    let mut sim = Sim::new(&[]);
    sim.ports.device.borrow_mut().unplugged = true;
    assert_eq!(sim.run_until(S), Some(Step::Failed(Exit::Device)));
    assert_eq!((sim.now(), sim.ports.health.len()), (0, 1), "only the Starting record");
}

#[test]
fn stop_sends_zero_then_torque_off_and_a_torque_off_state() {
    let mut sim = Sim::new(&[(1_005 * MS, Input::Command(2.0, 2.0)), (1_100 * MS, Input::Stop)]);
    assert_eq!(sim.run_until(2 * S), Some(Step::Stop(Exit::Ok)));
    assert_eq!(sim.now(), 1_100 * MS, "the signal ended the wait");
    let before = sim.log().len();
    sim.node.stop(&mut sim.ports);
    let tail: Vec<Option<(u16, Vec<u8>)>> =
        sim.log()[before..].iter().map(|r| r.write().map(|(a, d)| (a, d.to_vec()))).collect();
    assert_eq!(tail.len(), 2);
    assert_eq!(
        tail[0].as_ref().map(|w| (w.0, w.1.iter().all(|b| *b == 0))),
        Some((opencr::CMD_VELOCITY_ADDRESS, true))
    );
    assert_eq!(tail[1], Some((opencr::MOTOR_TORQUE_ENABLE.address, vec![0])));
    let last = sim.ports.states.last().map(|s| (s.t_ns, s.flags));
    assert_eq!(last, Some((1_100 * MS, WheelStateFlags::TORQUE_OFF)));
    assert_eq!(sim.ports.health.last().map(|h| h.state), Some(HealthState::Stopping.code()));
    // Once only.
    sim.node.stop(&mut sim.ports);
    assert_eq!(sim.log().len(), before + 2);
}

#[test]
fn a_dead_daemon_is_scanned_for_once_its_command_is_overdue_and_the_wheels_zero_at_once() {
    // The daemon at 100 Hz from 1.0 s, killed after its command at 1.2 s.
    let commands: Vec<(u64, Input)> = (0..=20).map(|k| (S + k * 10 * MS, Input::Command(2.0, 2.0))).collect();
    let mut sim = Sim::new(&commands);
    sim.ports.dead_on_scan = 1;
    assert_eq!(sim.run_until(1_300 * MS), None);
    // Overdue a quarter interval (2.5 ms) after the next command was due: one scan, which
    // finds it dead, and the zero goes out in the same instant.
    assert_eq!(sim.ports.scans.first(), Some(&(1_212_500_000)));
    let first_zero = sim.velocities(S + 1).iter().find(|(_, raw)| *raw == 0).map(|(t, _)| *t);
    assert_eq!(first_zero, Some(1_212_500_000));
    // Before that, with the rhythm learnt, the node polled for each command from 100 us
    // before it was due to 250 us after.
    assert!(sim.wakes.contains(&(1_189_900_000, Wake::spin_until(1_190_250_000))), "{:?}", &sim.wakes[..40]);
}

impl Sim {
    /// A sim whose host publishes the battery, the board's registers set to `centivolts` and
    /// `centipercent`.
    fn with_battery(centivolts: u32, centipercent: u32) -> Self {
        let mut sim = Sim::new(&[]);
        sim.ports.battery_wanted = true;
        {
            let mut d = sim.ports.device.borrow_mut();
            let table = d.bus.device_mut().table_mut();
            assert!(table.set_u32(opencr::BATTERY_VOLTAGE.address, centivolts).is_ok());
            assert!(table.set_u32(opencr::BATTERY_PERCENTAGE.address, centipercent).is_ok());
        }
        sim
    }

    /// When the device received each battery read.
    fn battery_reads(&self) -> Vec<u64> {
        let address = opencr::BATTERY_VOLTAGE.address.to_le_bytes();
        self.log()
            .iter()
            .filter(|r| r.instruction == Instruction::READ && r.params.get(..2) == Some(&address[..]))
            .map(|r| r.t_ns)
            .collect()
    }
}

#[test]
fn a_failed_battery_publish_is_counted_and_the_bridge_goes_on() {
    let mut sim = Sim::with_battery(1160, 6_667);
    sim.ports.battery_send_fails = true;
    assert_eq!(sim.run_until(3_500 * MS), None, "the bridge does not stop");
    let b = sim.node.device.battery_counters();
    assert_eq!((b.publish_errors, b.published, b.read_errors), (4, 0, 0), "reads at 0, 1, 2, 3 s: {b:?}");
    assert_eq!(sim.state_times(0, 3_500 * MS).len(), 176, "a state every 20 ms throughout");
    assert_eq!(sim.ports.keep_alives, 176, "every cycle healthy");
}

#[test]
fn the_battery_is_read_after_the_cycles_wheel_state_is_published() {
    let mut sim = Sim::with_battery(1160, 6_667);
    assert_eq!(sim.run_until(2_500 * MS), None);
    let reads = sim.battery_reads();
    assert_eq!(reads.len(), 3, "once a second: {reads:?}");
    for t in &reads {
        // The cycle that made the read had published its state before.
        let state = sim.ports.states.iter().rev().find(|s| s.t_ns <= *t).unwrap();
        let velocity = sim.velocities(0).into_iter().rev().find(|(v, _)| v <= t).unwrap().0;
        assert!(velocity <= state.t_ns && state.t_ns <= *t, "write {velocity}, state {}, read {t}", state.t_ns);
        assert!(t - state.t_ns < 20 * MS);
    }
    let got: Vec<(f64, f64)> = sim.ports.batteries.iter().map(|b| (b.voltage_v, b.charge_percent)).collect();
    assert_eq!(got, [(11.6, 66.67); 3]);
    // The wheel cycle keeps its 20 ms period across the reads.
    assert!(gaps(&sim.state_times(0, 2_500 * MS)).iter().all(|g| *g == 20 * MS));
}

#[test]
fn a_charge_over_100_percent_is_clamped() {
    // The firmware maps 10.5 .. 12.3 V to 0 .. 100 % without a clamp: a 12.6 V pack reads 116.67 %.
    let mut sim = Sim::with_battery(1260, 11_667);
    assert_eq!(sim.run_until(1_500 * MS), None);
    let got: Vec<(f64, f64)> = sim.ports.batteries.iter().map(|b| (b.voltage_v, b.charge_percent)).collect();
    assert_eq!(got, [(12.6, 100.0); 2]);
    assert_eq!(sim.node.device.battery_counters().charge_clamped, 2);
}
