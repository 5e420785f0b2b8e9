//! The driver's loop in virtual time: a fake port whose bytes arrive at set times, a fake
//! bus, and a loop that polls the node when its wake says (earlier when input arrives).
//! Every number is a virtual time; nothing sleeps.

use std::collections::VecDeque;
use std::io;

use lightseek_bus::payload::fault;
use lightseek_bus::{Health, HealthState, LightFlags, LightSample};
use lightseek_device::LightPort;
use lightseek_lux::{MAX_FORMATTED_LEN, format_sample};
use lightseek_runtime::Wake;
use lightseek_sensor_driver::config::{FileConfig, Settings};
use lightseek_sensor_driver::health::LinkState;
use lightseek_sensor_driver::link::OpenPortError;
use lightseek_sensor_driver::node::{DriverNode, DriverPoll};
use lightseek_sensor_driver::ports::DriverPorts;

const MS: u64 = 1_000_000;
const S: u64 = 1_000_000_000;

/// What the port delivers at a time.
enum Arrival {
    Bytes(Vec<u8>),
    Error(io::ErrorKind),
}

/// The virtual world around the node.
#[derive(Default)]
struct World {
    now_ns: u64,
    /// Opens fail before this time.
    present_from_ns: u64,
    open: bool,
    /// One read takes at most one arrival that is due.
    arrivals: VecDeque<(u64, Arrival)>,
    open_attempts_ns: Vec<u64>,
    samples: Vec<LightSample>,
    health: Vec<(u64, Health)>,
    closes: u32,
}

impl World {
    fn at(&mut self, t_ns: u64, arrival: Arrival) {
        self.arrivals.push_back((t_ns, arrival));
    }

    /// (time, state, fault) of each health record.
    fn health_log(&self) -> Vec<(u64, Option<HealthState>, u32)> {
        self.health.iter().map(|(t, h)| (*t, h.health_state(), h.fault)).collect()
    }
}

impl LightPort for World {
    type OpenError = OpenPortError;

    fn open_port(&mut self) -> Result<(), OpenPortError> {
        self.open_attempts_ns.push(self.now_ns);
        if self.now_ns >= self.present_from_ns {
            self.open = true;
            Ok(())
        } else {
            Err(OpenPortError::Missing { port: "/dev/fake".into() })
        }
    }

    fn read_port(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        assert!(self.open, "read while closed");
        match self.arrivals.front() {
            Some((t, _)) if *t <= self.now_ns => {}
            _ => return Err(io::ErrorKind::WouldBlock.into()),
        }
        match self.arrivals.pop_front() {
            Some((_, Arrival::Bytes(bytes))) => {
                buf[..bytes.len()].copy_from_slice(&bytes);
                Ok(bytes.len())
            }
            Some((_, Arrival::Error(kind))) => Err(kind.into()),
            None => Err(io::ErrorKind::WouldBlock.into()),
        }
    }

    fn close_port(&mut self) {
        self.open = false;
        self.closes += 1;
    }

    fn port_name(&self) -> &str {
        "/dev/fake"
    }
}

impl DriverPorts for World {
    type Error = &'static str;
    type Light = Self;

    fn light_port(&mut self) -> &mut Self {
        self
    }

    fn send_sample(&mut self, mut sample: LightSample) -> Result<(), &'static str> {
        sample.seq = self.samples.len() as u64 + 1;
        self.samples.push(sample);
        Ok(())
    }

    fn send_health(&mut self, health: Health) -> Result<(), &'static str> {
        self.health.push((self.now_ns, health));
        Ok(())
    }

    fn now_ns(&mut self) -> u64 {
        self.now_ns
    }
}

fn settings(health_period_ms: u64, wait_for_port: bool) -> Settings {
    let mut config = FileConfig::default();
    config.health.period_ms = health_period_ms;
    match Settings::validate(&config, wait_for_port) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn line(seq: u32, device_ms: u32, value: f64) -> Vec<u8> {
    let mut out = [0u8; MAX_FORMATTED_LEN];
    match format_sample(seq, device_ms, value, &mut out) {
        Ok(n) => out[..n].to_vec(),
        Err(e) => panic!("{e}"),
    }
}

/// Polls `node` as its wakes say until virtual time passes `end_ns`; input that arrives
/// before a wake ends it early. Returns every (poll time, wake).
fn run_until(node: &mut DriverNode, world: &mut World, end_ns: u64) -> Vec<(u64, Wake)> {
    let mut wakes = Vec::new();
    while world.now_ns <= end_ns {
        assert!(wakes.len() < 100_000, "the node does not let time pass");
        let Some(wake) = node.poll(world.now_ns, world).wake() else { break };
        wakes.push((world.now_ns, wake));
        let mut next_ns = wake.at_ns;
        if wake.on_input
            && world.open
            && let Some((t, _)) = world.arrivals.front()
        {
            next_ns = next_ns.min(*t);
        }
        world.now_ns = next_ns.max(world.now_ns);
    }
    wakes
}

/// A node started at t = 0 whose port opens.
fn started(health_period_ms: u64) -> (DriverNode, World) {
    let mut world = World::default();
    let mut node = DriverNode::new(&settings(health_period_ms, false), 0);
    assert!(matches!(node.poll(0, &mut world), DriverPoll::Ready(w) if w == Wake::at(0)));
    (node, world)
}

#[test]
fn start_publishes_starting_then_the_state_and_idles_on_input_at_the_read_timeout() {
    let (mut node, mut world) = started(1_000);
    // Connected with nothing to read: back on input, or after serial.read_timeout_ms (20 ms).
    assert!(matches!(node.poll(0, &mut world), DriverPoll::Wake(w) if w == Wake::at_or_input(20 * MS)));
    assert_eq!(world.open_attempts_ns, [0]);
    assert_eq!(
        world.health_log(),
        [(0, Some(HealthState::Starting), fault::NONE), (0, Some(HealthState::Running), fault::NONE)]
    );
    assert_eq!(node.link_state(), LinkState::Connected);
}

#[test]
fn a_missing_port_at_start_exits_after_a_stopping_record() {
    let mut world = World { present_from_ns: u64::MAX, ..World::default() };
    let mut node = DriverNode::new(&settings(1_000, false), 0);
    assert!(matches!(node.poll(0, &mut world), DriverPoll::Exit(OpenPortError::Missing { .. })));
    let states: Vec<_> = world.health_log().into_iter().map(|(t, s, _)| (t, s)).collect();
    assert_eq!(states, [(0, Some(HealthState::Starting)), (0, Some(HealthState::Stopping))]);
    // Nothing more happens.
    assert!(matches!(node.poll(5 * S, &mut world), DriverPoll::Wake(w) if w.at_ns == u64::MAX));
    assert_eq!(world.open_attempts_ns, [0]);
}

#[test]
fn a_line_split_over_two_reads_is_one_sample_stamped_at_the_second_read() {
    let (mut node, mut world) = started(1_000);
    let l = line(5, 50, 9.0);
    world.at(100 * MS, Arrival::Bytes(l[..8].to_vec()));
    world.at(103 * MS, Arrival::Bytes(l[8..].to_vec()));
    let wakes = run_until(&mut node, &mut world, 200 * MS);
    // The input ended the 20 ms waits at 100 ms and 103 ms.
    assert!(wakes.iter().any(|(t, _)| *t == 100 * MS) && wakes.iter().any(|(t, _)| *t == 103 * MS));
    assert_eq!(world.samples.len(), 1);
    let s = world.samples[0];
    assert_eq!((s.t_read_ns, s.t_publish_ns), (103 * MS, 103 * MS));
    assert_eq!((s.device_seq, s.device_ms, s.value, s.flags), (5, 50, 9.0, LightFlags::FIRST_AFTER_RESET));
}

#[test]
fn a_port_missing_with_wait_for_port_is_retried_with_doubling_backoff_up_to_the_max() {
    // serial.reconnect_min_ms 100, reconnect_max_ms 500 (the defaults).
    let mut world = World { present_from_ns: 2 * S, ..World::default() };
    let mut node = DriverNode::new(&settings(1_000, true), 0);
    assert!(matches!(node.poll(0, &mut world), DriverPoll::Ready(_)));
    // Disconnected: asleep (no input to wait for), at most 50 ms at a time.
    assert!(matches!(node.poll(0, &mut world), DriverPoll::Wake(w) if w == Wake::at(50 * MS)));
    run_until(&mut node, &mut world, 3 * S);
    // Delays 100, 200, 400, 500, 500 ms; the attempt at 2.2 s finds the port.
    assert_eq!(world.open_attempts_ns, [0, 100 * MS, 300 * MS, 700 * MS, 1_200 * MS, 1_700 * MS, 2_200 * MS]);
    assert!(world.open);
    let changes: Vec<_> = world
        .health_log()
        .windows(2)
        .filter(|w| w[0].1 != w[1].1 || w[0].2 != w[1].2)
        .map(|w| (w[1].0, w[1].1, w[1].2))
        .collect();
    assert_eq!(
        changes,
        [
            (0, Some(HealthState::Degraded), fault::DEVICE_DISCONNECTED),
            (2_200 * MS, Some(HealthState::Running), fault::NONE)
        ]
    );
    // The first open is not a reconnect.
    assert_eq!(node.driver().counters().reconnects, 0);
}

#[test]
fn one_second_without_a_valid_sample_goes_silent_and_publishes_health_at_once() {
    let (mut node, mut world) = started(1_000);
    world.at(500 * MS, Arrival::Bytes(line(0, 0, 1.0)));
    // Garbage keeps bytes flowing but is no valid sample.
    world.at(1_200 * MS, Arrival::Bytes(b"garbage\r\n".to_vec()));
    world.at(2_000 * MS, Arrival::Bytes(line(1, 1_500, 2.0)));
    run_until(&mut node, &mut world, 2_100 * MS);
    assert_eq!(
        world.health_log(),
        [
            (0, Some(HealthState::Starting), fault::NONE),
            (0, Some(HealthState::Running), fault::NONE),
            (1_000 * MS, Some(HealthState::Running), fault::NONE),
            // 1 s after the sample at 0.5 s, not at the next 20 ms idle pass.
            (1_500 * MS + 1, Some(HealthState::Degraded), fault::DEVICE_TIMEOUT),
            // Samples again: at once too.
            (2_000 * MS, Some(HealthState::Running), fault::NONE),
        ]
    );
    assert_eq!(node.link_state(), LinkState::Connected);
}

#[test]
fn health_goes_out_every_health_period_ms() {
    let (mut node, mut world) = started(250);
    run_until(&mut node, &mut world, 1_100 * MS);
    let times: Vec<u64> = world.health.iter().map(|(t, _)| *t).collect();
    assert_eq!(times, [0, 0, 250 * MS, 500 * MS, 750 * MS, 1_000 * MS]);
    assert!(world.health.iter().skip(1).all(|(_, h)| h.health_state() == Some(HealthState::Running)));
}

#[test]
fn a_replug_sets_first_after_reset_on_the_next_sample() {
    let (mut node, mut world) = started(1_000);
    world.at(10 * MS, Arrival::Bytes(line(0, 0, 1.0)));
    world.at(20 * MS, Arrival::Bytes(line(1, 10, 1.0)));
    world.at(30 * MS, Arrival::Error(io::ErrorKind::BrokenPipe));
    // Reopened after reconnect_min_ms (at 130 ms); the board restarts its count.
    world.at(150 * MS, Arrival::Bytes(line(0, 0, 3.0)));
    world.at(160 * MS, Arrival::Bytes(line(1, 10, 3.0)));
    run_until(&mut node, &mut world, 200 * MS);
    assert_eq!(world.open_attempts_ns, [0, 130 * MS]);
    assert_eq!(world.closes, 1);
    let got: Vec<_> = world.samples.iter().map(|s| (s.t_read_ns, s.value, s.flags)).collect();
    assert_eq!(
        got,
        [
            (10 * MS, 1.0, LightFlags::FIRST_AFTER_RESET),
            (20 * MS, 1.0, LightFlags::NONE),
            (150 * MS, 3.0, LightFlags::FIRST_AFTER_RESET),
            (160 * MS, 3.0, LightFlags::NONE),
        ]
    );
    let c = node.driver().counters();
    assert_eq!((c.reconnects, c.read_errors), (1, 1));
    let states: Vec<_> = world.health_log().into_iter().skip(2).collect();
    assert_eq!(
        states,
        [
            (30 * MS, Some(HealthState::Degraded), fault::DEVICE_DISCONNECTED),
            (130 * MS, Some(HealthState::Running), fault::NONE)
        ]
    );
}

#[test]
fn stop_closes_the_port_and_publishes_stopping_last() {
    let (mut node, mut world) = started(1_000);
    run_until(&mut node, &mut world, 50 * MS);
    node.stop(world.now_ns, &mut world);
    assert!(!world.open);
    assert_eq!(world.health.last().map(|(_, h)| h.health_state()), Some(Some(HealthState::Stopping)));
    let n = world.health.len();
    assert!(matches!(node.poll(world.now_ns + S, &mut world), DriverPoll::Wake(w) if w.at_ns == u64::MAX));
    assert_eq!(world.health.len(), n);
}
