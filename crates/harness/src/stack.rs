//! One robot's whole stack in virtual time: the world (tb3-sim's loop with the fake light
//! board and the emulated OpenCR or XL430 pair), the sensor-driver, lightseekd and the
//! motor-bridge, each its own process's loop, on one in-memory bus and two serial lines.
//! [`Stack::step`] runs the next poll due; processes can be stopped, killed and restarted.
//! Wake-ups are late by the latency model's timer and event draws, as on the machine the
//! figures come from; every draw comes from the run's seed, so a run is a pure function of
//! its [`StackConfig`].

use std::cell::RefCell;
use std::rc::Rc;

use lightseek_bus::ProcessKind;
use lightseek_daemon::ValidDaemonConfig;
use lightseek_runtime::{WaitHow, Wake};
use lightseek_tb3_sim::node::WorldSettings;

use crate::agenda::Agenda;
use crate::clock::SimClock;
use crate::host::{BridgeHost, BridgeState, DaemonHost, DriverHost, WorldFailure, WorldHost};
use crate::latency::{Hop, LatencyModel};
use crate::serial::{DeviceEnd, DeviceRunner, HostEnd, SerialLine, SharedLine};
use crate::stack_bus::{SharedBus, StackBus};

/// The stack's processes, as the agenda numbers them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Proc {
    /// tb3-sim: the world and the emulated devices.
    World = 0,
    /// sensor-driver.
    Driver = 1,
    /// lightseekd.
    Daemon = 2,
    /// motor-bridge.
    Bridge = 3,
}

impl Proc {
    /// Every process, in agenda order.
    pub const ALL: [Proc; 4] = [Proc::World, Proc::Driver, Proc::Daemon, Proc::Bridge];

    /// The process's health topic.
    pub const fn kind(self) -> ProcessKind {
        match self {
            Proc::World => ProcessKind::Sim,
            Proc::Driver => ProcessKind::SensorDriver,
            Proc::Daemon => ProcessKind::Daemon,
            Proc::Bridge => ProcessKind::MotorBridge,
        }
    }

    fn from_index(i: usize) -> Option<Proc> {
        Proc::ALL.get(i).copied()
    }
}

/// Which latencies a run draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LatencyKind {
    /// The figures `lightseek bench` measured ([`LatencyModel::measured`]).
    #[default]
    Measured,
    /// None: every hop instantaneous.
    Ideal,
}

impl LatencyKind {
    /// Stream `stream` of `seed` with these latencies.
    pub fn model(self, seed: u64, stream: u64) -> LatencyModel {
        match self {
            LatencyKind::Measured => LatencyModel::measured(seed, stream),
            LatencyKind::Ideal => LatencyModel::ideal(seed, stream),
        }
    }
}

/// Everything a run is made of.
#[derive(Debug, Clone)]
pub struct StackConfig {
    /// lightseekd's configuration.
    pub daemon: ValidDaemonConfig,
    /// motor-bridge's.
    pub bridge: lightseek_motor_bridge::config::Settings,
    /// sensor-driver's.
    pub driver: lightseek_sensor_driver::config::Settings,
    /// The world's (its duration ends the run).
    pub world: WorldSettings,
    /// Seeds every latency draw.
    pub seed: u64,
    /// Which latencies.
    pub latency: LatencyKind,
}

/// Why a run had to stop.
#[derive(Debug, thiserror::Error)]
pub enum StackError {
    /// The emulated motor device refused its own control table (a bug in the emulator).
    #[error("world: {0}")]
    World(#[from] WorldFailure),
}

/// Shortest gap between two polls of one process: a poll asking to run again at once still
/// costs the loop an iteration (about a microsecond), so time always moves.
const MIN_POLL_GAP_NS: u64 = 1_000;

/// Start of the virtual clock: far enough from 0 that no stamp arithmetic meets it.
pub const START_NS: u64 = 1_000_000_000;

/// A whole stack.
pub struct Stack {
    cfg: StackConfig,
    clock: SimClock,
    bus: SharedBus,
    agenda: Agenda,
    world: Rc<RefCell<WorldHost>>,
    /// The world's first failure inside a bridge transaction (reported by the next step).
    world_failure: Rc<RefCell<Option<WorldFailure>>>,
    runner: DeviceRunner,
    light_line: SharedLine,
    motor_line: SharedLine,
    driver: Option<DriverHost>,
    daemon: Option<DaemonHost>,
    bridge: Option<BridgeHost>,
    /// Wake-up draws of the scheduler, one stream per process.
    wakes: [LatencyModel; 4],
    /// Per process: the wake it asked for and the input time already taken into account.
    waiting: [Option<(Wake, Option<u64>)>; 4],
    /// Starts of each process (restarts draw new streams).
    starts: [u64; 4],
    world_done: bool,
    polls: u64,
}

impl std::fmt::Debug for Stack {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stack")
            .field("now_ns", &self.clock.now_ns())
            .field("polls", &self.polls)
            .finish_non_exhaustive()
    }
}

impl Stack {
    /// The world and all three processes started at [`START_NS`].
    ///
    /// # Errors
    /// The emulated motor device cannot boot.
    pub fn new(cfg: StackConfig) -> Result<Self, StackError> {
        let clock = SimClock::new(START_NS);
        let bus = StackBus::shared();
        let model = |stream: u64| cfg.latency.model(cfg.seed, stream);
        let light_line = SerialLine::shared(model(100));
        let motor_line = SerialLine::shared(model(101));
        let world = WorldHost::start(
            cfg.world.clone(),
            DeviceEnd::new(Rc::clone(&light_line), clock.clone()),
            DeviceEnd::new(Rc::clone(&motor_line), clock.clone()),
            &bus,
            &clock,
            model(0),
        )?;
        let world = Rc::new(RefCell::new(world));
        let world_failure = Rc::new(RefCell::new(None));
        let runner: DeviceRunner = {
            let (world, bus, clock, failure) =
                (Rc::clone(&world), Rc::clone(&bus), clock.clone(), Rc::clone(&world_failure));
            Rc::new(move |t_ns: u64| {
                clock.advance_to(t_ns);
                // Re-entry cannot happen (the world never calls the bridge); skip if it did.
                if let Ok(mut w) = world.try_borrow_mut()
                    && let Err(e) = w.poll(&bus, &clock)
                {
                    failure.borrow_mut().get_or_insert(e);
                }
            })
        };
        let wakes = [model(10), model(11), model(12), model(13)];
        let mut stack = Stack {
            cfg,
            clock,
            bus,
            agenda: Agenda::new(Proc::ALL.len()),
            world,
            world_failure,
            runner,
            light_line,
            motor_line,
            driver: None,
            daemon: None,
            bridge: None,
            wakes,
            waiting: [None; 4],
            starts: [0; 4],
            world_done: false,
            polls: 0,
        };
        stack.agenda.set(Proc::World as usize, START_NS);
        for p in [Proc::Driver, Proc::Daemon, Proc::Bridge] {
            stack.start(p);
        }
        Ok(stack)
    }

    /// The virtual time now.
    pub fn now_ns(&self) -> u64 {
        self.clock.now_ns()
    }

    /// Seconds of world time since the start.
    pub fn t_s(&self) -> f64 {
        self.clock.now_ns().saturating_sub(START_NS) as f64 * 1e-9
    }

    /// The shared clock.
    pub fn clock(&self) -> &SimClock {
        &self.clock
    }

    /// The bus (subscribe to judge a run, as a recorder would).
    pub fn bus(&self) -> &SharedBus {
        &self.bus
    }

    /// The world process.
    pub fn world(&self) -> std::cell::Ref<'_, WorldHost> {
        self.world.borrow()
    }

    /// lightseekd, while it runs.
    pub fn daemon(&self) -> Option<&DaemonHost> {
        self.daemon.as_ref()
    }

    /// motor-bridge, while it runs.
    pub fn bridge(&self) -> Option<&BridgeHost> {
        self.bridge.as_ref()
    }

    /// sensor-driver, while it runs.
    pub fn driver(&self) -> Option<&DriverHost> {
        self.driver.as_ref()
    }

    /// The light line (to pull the cable from outside, or look at its counters).
    pub fn light_line(&self) -> &SharedLine {
        &self.light_line
    }

    /// The motor line.
    pub fn motor_line(&self) -> &SharedLine {
        &self.motor_line
    }

    /// True while `p` runs.
    pub fn is_running(&self, p: Proc) -> bool {
        match p {
            Proc::World => !self.world_done,
            Proc::Driver => self.driver.is_some(),
            Proc::Daemon => self.daemon.is_some(),
            Proc::Bridge => self.bridge.is_some(),
        }
    }

    /// Polls run so far.
    pub fn polls(&self) -> u64 {
        self.polls
    }

    /// Stretches every later wake-up and delivery delay of the processes by `scale` (a
    /// clock-jitter fault; 1.0 is as measured).
    pub fn set_jitter_scale(&mut self, scale: f64) {
        for w in &mut self.wakes {
            w.set_scale(scale);
        }
    }

    /// Starts process `p` (again) now, as its systemd unit would after a crash.
    pub fn start(&mut self, p: Proc) {
        let stream = 1000 * (p as u64 + 1) + self.starts[p as usize];
        self.starts[p as usize] += 1;
        let model = self.cfg.latency.model(self.cfg.seed, stream);
        let (bus, clock) = (&self.bus, &self.clock);
        match p {
            Proc::World => return,
            Proc::Driver => {
                let end = HostEnd::new(Rc::clone(&self.light_line), clock.clone());
                self.driver = Some(DriverHost::start(&self.cfg.driver, end, bus, clock, model));
            }
            Proc::Daemon => self.daemon = Some(DaemonHost::start(&self.cfg.daemon, bus, clock, model)),
            Proc::Bridge => {
                let end = HostEnd::new(Rc::clone(&self.motor_line), clock.clone());
                self.bridge =
                    Some(BridgeHost::start(&self.cfg.bridge, end, Rc::clone(&self.runner), bus, clock, model));
            }
        }
        self.waiting[p as usize] = None;
        self.agenda.set(p as usize, self.clock.now_ns());
    }

    /// Stops process `p` cleanly (SIGTERM): its own stop sequence runs.
    pub fn stop(&mut self, p: Proc) {
        let (bus, clock) = (&self.bus, &self.clock);
        match p {
            Proc::World => return,
            Proc::Driver => {
                if let Some(mut d) = self.driver.take() {
                    d.stop(bus, clock);
                }
            }
            Proc::Daemon => {
                if let Some(mut d) = self.daemon.take() {
                    d.stop(bus, clock);
                }
            }
            Proc::Bridge => {
                if let Some(mut b) = self.bridge.take() {
                    b.stop(bus, clock);
                }
            }
        }
        self.agenda.cancel(p as usize);
        self.waiting[p as usize] = None;
    }

    /// Kills process `p` (SIGKILL): nothing of its stop sequence runs.
    pub fn kill(&mut self, p: Proc) {
        match p {
            Proc::World => return,
            Proc::Driver => {
                if let Some(mut d) = self.driver.take() {
                    d.kill(&self.bus);
                }
            }
            Proc::Daemon => {
                if let Some(mut d) = self.daemon.take() {
                    d.kill(&self.bus);
                }
            }
            Proc::Bridge => {
                if let Some(mut b) = self.bridge.take() {
                    b.kill(&self.bus);
                }
            }
        }
        self.agenda.cancel(p as usize);
        self.waiting[p as usize] = None;
    }

    /// When the next poll is due (none once the world's duration passed).
    pub fn next_ns(&mut self) -> Option<u64> {
        if self.world_done { None } else { self.agenda.peek_ns() }
    }

    /// Runs the next poll due; the process that ran, or `None` once the run is over.
    ///
    /// # Errors
    /// An emulator bug.
    pub fn step(&mut self) -> Result<Option<Proc>, StackError> {
        if self.world_done {
            return Ok(None);
        }
        let Some((t, who)) = self.agenda.pop() else { return Ok(None) };
        let Some(p) = Proc::from_index(who) else { return Ok(None) };
        self.clock.advance_to(t);
        let world_polls = self.world.borrow().polls();
        let now = self.clock.now_ns();
        self.polls += 1;
        let wake = match p {
            Proc::World => {
                let w = self.world.borrow_mut().poll(&self.bus, &self.clock)?;
                if w.is_none() {
                    self.world_done = true;
                }
                w
            }
            Proc::Driver => self.driver.as_mut().and_then(|d| d.poll(&self.bus, &self.clock)),
            Proc::Daemon => self.daemon.as_mut().map(|d| d.poll(&self.bus, &self.clock)),
            Proc::Bridge => match self.bridge.as_mut().map(|b| b.poll(&self.bus, &self.clock)) {
                Some(BridgeState::Running(w)) => Some(w),
                Some(BridgeState::Exited(_)) => {
                    // The process ended by itself (the device never came up, or it stopped).
                    self.bridge = None;
                    None
                }
                None => None,
            },
        };
        if let Some(e) = self.world_failure.borrow_mut().take() {
            return Err(e.into());
        }
        match wake {
            Some(w) => self.schedule(p, now, w),
            None => {
                self.agenda.cancel(who);
                self.waiting[who] = None;
            }
        }
        // A bridge transaction ran the world: its next wake is what it said last.
        if p != Proc::World && !self.world_done && self.world.borrow().polls() != world_polls {
            let w = self.world.borrow().wake();
            self.schedule(Proc::World, self.clock.now_ns(), w);
        }
        self.check_inputs();
        Ok(Some(p))
    }

    /// Runs every poll due up to `t_ns` (virtual), or until the run ends.
    ///
    /// # Errors
    /// An emulator bug.
    pub fn run_until(&mut self, t_ns: u64) -> Result<(), StackError> {
        while self.next_ns().is_some_and(|n| n <= t_ns) {
            self.step()?;
        }
        self.clock.advance_to(t_ns);
        Ok(())
    }

    /// Books `p`'s next poll for the wake it asked for at `now`: a timed wait wakes late by a
    /// timer draw, a spin exactly on time; never sooner than [`MIN_POLL_GAP_NS`] after now.
    fn schedule(&mut self, p: Proc, now: u64, wake: Wake) {
        let i = p as usize;
        let late = match wake.how {
            WaitHow::Spin => 0,
            WaitHow::Sleep if wake.at_ns > now => self.wakes[i].draw(Hop::TimerLate),
            WaitHow::Sleep => 0,
        };
        let at = wake.at_ns.saturating_add(late).max(now + MIN_POLL_GAP_NS);
        self.agenda.set(i, at);
        self.waiting[i] = Some((wake, None));
    }

    /// Moves a waiting process's poll earlier when its input has arrived: a serial byte
    /// wakes its reader when it is readable, a bus event after an event wake-up draw (a spin
    /// sees the sample at once).
    fn check_inputs(&mut self) {
        let now = self.clock.now_ns();
        for p in Proc::ALL {
            let i = p as usize;
            let Some((wake, seen)) = self.waiting[i] else { continue };
            if !wake.on_input {
                continue;
            }
            let input = match p {
                Proc::World => self.world.borrow().input_ns(self.motor_line.borrow().next_to_device_ns()),
                Proc::Driver => self.driver.as_ref().and_then(DriverHost::input_ns),
                Proc::Daemon => self.daemon.as_ref().and_then(|d| d.input_ns(&self.bus)),
                Proc::Bridge => self.bridge.as_ref().and_then(|b| b.input_ns(&self.bus)),
            };
            let Some(t_in) = input else { continue };
            if seen == Some(t_in) {
                continue;
            }
            self.waiting[i] = Some((wake, Some(t_in)));
            let serial = matches!(p, Proc::World | Proc::Driver);
            let delay = if serial || wake.how == WaitHow::Spin { 0 } else { self.wakes[i].draw(Hop::EventWake) };
            let at = t_in.max(now).saturating_add(delay);
            if self.agenda.pending(i).is_none_or(|pending| at < pending) {
                self.agenda.set(i, at);
            }
        }
    }
}
