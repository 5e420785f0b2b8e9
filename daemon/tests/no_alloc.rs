//! The daemon's per-tick path (input handling, the tick, timing and health bookkeeping) and
//! the loop around it (`DaemonNode::poll`) allocate nothing: counted with a global allocator.
//! The bus sends are outside it.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use lightseek_bus::{
    CommandSource, FleetPeer, LightSample, ManualCommand, ModeAction, ModeRequest, OperatingMode, PeerFlags, WheelState,
};
use lightseek_daemon::{DaemonConfig, DaemonLoop, Schedule, StartMode};
use lightseek_testkit::{CountingAlloc, allocations_during};

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

/// A neighbour 0.4 m ahead with a gradient, reported at `t_ns`: the tick's fleet stage
/// (fusion, separation, the table) runs on every tick it comes.
fn neighbour(t_ns: u64) -> FleetPeer {
    let mut p = FleetPeer::zeroed();
    (p.robot_id, p.t_sample_ns, p.x_m, p.y_m, p.pos_bound_m, p.light) = (2, t_ns, 0.4, 0.1, 0.05, 120.0);
    (p.grad_x, p.grad_y, p.p_xx, p.p_yy) = (0.5, 0.1, 0.04, 0.04);
    p.flags.insert(PeerFlags::POSITION_VALID);
    p.flags.insert(PeerFlags::ESTIMATE_VALID);
    p
}

#[test]
fn a_daemon_tick_allocates_nothing() {
    let cfg = DaemonConfig::default().validate().unwrap();
    let mut daemon = DaemonLoop::new(&cfg, 0);
    let mut schedule = Schedule::new(cfg.period_ns(), 0);
    let mut light = LightSample::zeroed();
    let mut wheels = WheelState::zeroed();
    let mut sum = 0.0;
    let n = allocations_during(|| {
        for k in 1..=20_000_u64 {
            let now = schedule.next_deadline() + if k == 9000 { 35_000_000 } else { 0 };
            let missed = schedule.woke(now);
            let new_light = (k % 2 == 0 && !(5000..5100).contains(&k)).then(|| {
                light.seq += 1;
                light.t_read_ns = now;
                light.value = if k == 7000 { f64::NAN } else { 100.0 + (k as f64 * 0.01).sin() };
                light
            });
            wheels.seq += 1;
            wheels.left_ticks = wheels.left_ticks.wrapping_add(3);
            wheels.right_ticks = wheels.right_ticks.wrapping_add(5);
            if k % 10 == 0 && k < 15_000 {
                daemon.take_peers(&[neighbour(now)]);
            }
            let mut out = daemon.step(now, new_light.as_slice(), Some(wheels));
            let e = daemon.estimate();
            sum += e.grad_x + e.x_m;
            daemon.account(&mut out.telemetry, schedule.overruns(), missed, 1000);
            let h = daemon.health(k, now);
            sum += out.command.left_radps + out.telemetry.a_x + h.counters[0] as f64;
        }
    });
    assert!(sum.is_finite());
    assert_eq!(schedule.overruns(), 3);
    assert_eq!(n, 0, "the daemon's tick allocated {n} times");
}

/// A bus that delivers one sample every other tick (and a request or a manual command when
/// told) and counts what is sent, allocating nothing.
struct CountingPorts {
    now_ns: u64,
    pending: Option<LightSample>,
    request: Option<ModeRequest>,
    manual: Option<(u128, ManualCommand)>,
    sent: u64,
    modes: u64,
    estimates: u64,
}

impl lightseek_daemon::DaemonPorts for CountingPorts {
    type Error = std::convert::Infallible;

    fn now_ns(&mut self) -> u64 {
        self.now_ns
    }

    fn drain_light(&mut self, buf: &mut [LightSample]) -> Result<lightseek_bus::Drained, Self::Error> {
        let kept = match self.pending.take() {
            Some(s) => {
                buf[0] = s;
                1
            }
            None => 0,
        };
        Ok(lightseek_bus::Drained { kept, dropped: 0 })
    }

    fn take_light_events(&mut self) -> Result<lightseek_bus::EventSummary, Self::Error> {
        Ok(lightseek_bus::EventSummary::default())
    }

    fn receive_wheels(&mut self) -> Result<Option<WheelState>, Self::Error> {
        Ok(None)
    }

    fn send_command(&mut self, _: lightseek_bus::WheelCommand) -> Result<(), Self::Error> {
        self.sent += 1;
        Ok(())
    }

    fn commands_published(&self) -> u64 {
        self.sent
    }

    fn send_telemetry(&mut self, _: lightseek_bus::EscTelemetry) -> Result<(), Self::Error> {
        Ok(())
    }

    fn send_estimate(&mut self, _: lightseek_bus::GradientEstimate) -> Result<(), Self::Error> {
        self.estimates += 1;
        Ok(())
    }

    fn drain_peers(&mut self, buf: &mut [FleetPeer]) -> Result<lightseek_bus::Drained, Self::Error> {
        // A report every tenth estimate, as a 10 Hz link would.
        let kept = if self.estimates % 10 == 9 && self.now_ns < 150_000_000_000 {
            buf[0] = neighbour(self.now_ns);
            1
        } else {
            0
        };
        Ok(lightseek_bus::Drained { kept, dropped: 0 })
    }

    fn send_health(&mut self, _: lightseek_bus::Health) -> Result<(), Self::Error> {
        Ok(())
    }

    fn receive_request(&mut self) -> Result<Option<ModeRequest>, Self::Error> {
        Ok(self.request.take())
    }

    fn receive_manual(&mut self) -> Result<Option<(u128, ManualCommand)>, Self::Error> {
        Ok(self.manual.take())
    }

    fn send_mode(&mut self, _: lightseek_bus::ModeState) -> Result<(), Self::Error> {
        self.modes += 1;
        Ok(())
    }

    fn scan_dead_nodes(&mut self) -> u64 {
        0
    }
}

#[test]
fn polling_the_daemon_node_allocates_nothing() {
    let cfg = DaemonConfig { start_mode: StartMode::Seeking, ..DaemonConfig::default() }.validate().unwrap();
    let mut node = lightseek_daemon::DaemonNode::new(&cfg, 0);
    let mut ports =
        CountingPorts { now_ns: 0, pending: None, request: None, manual: None, sent: 0, modes: 0, estimates: 0 };
    let mut modes_seen = [false; 5];
    let mut wake = node.poll(0, &mut ports);
    let mut light = LightSample::zeroed();
    let n = allocations_during(|| {
        for k in 1..=20_000_u64 {
            ports.now_ns = wake.at_ns;
            // Samples every other tick, 0.1 ms before it, except for a 200 ms gap (the late
            // wait and the scans) from tick 5000.
            if k % 2 == 0 && !(5000..5020).contains(&k) {
                light.seq += 1;
                (light.t_read_ns, light.value) = (wake.at_ns - 100_000, 100.0 + (k as f64 * 0.01).sin());
                ports.pending = Some(light);
            }
            // Every mode path: paused at 8000, manual (10 Hz) from 9000 to 9500, the deadman,
            // resumed (a fresh controller) at 11000.
            match k {
                8000 => ports.request = Some(ModeRequest::new(ModeAction::Pause, CommandSource::Test, 1, wake.at_ns)),
                9000..9500 if k % 10 == 0 => {
                    ports.manual = Some((1, ManualCommand::new(CommandSource::Test, 0.1, 0.3, wake.at_ns)));
                }
                11000 => ports.request = Some(ModeRequest::new(ModeAction::Resume, CommandSource::Test, 2, wake.at_ns)),
                _ => {}
            }
            wake = node.poll(wake.at_ns, &mut ports);
            modes_seen[node.mode().mode().code() as usize] = true;
        }
    });
    assert!(node.ticks() > 9_900, "{} ticks", node.ticks());
    let seen: Vec<OperatingMode> =
        (1..5).filter(|m| modes_seen[*m]).filter_map(|m| OperatingMode::from_code(m as u32)).collect();
    assert_eq!(seen, [OperatingMode::Paused, OperatingMode::Seeking, OperatingMode::Manual], "every mode path ran");
    assert_eq!(node.mode().state().deadman_stops, 1);
    assert!(ports.modes > 150, "{} mode records", ports.modes);
    assert!(ports.estimates > 9_000, "{} estimates", ports.estimates);
    assert_eq!(n, 0, "polling the node allocated {n} times");
}
