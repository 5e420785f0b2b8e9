//! The simulator's one loop as a sans-IO state machine: at 1 kHz on absolute deadlines it
//! integrates the world, lets the fake sensor and motor device talk over their links,
//! applies faults, records ground truth at 100 Hz and publishes Health every second; between
//! steps it answers the motor host as soon as it writes. Time comes in with each
//! [`WorldNode::poll`]; all I/O goes through [`WorldPorts`]. The binary drives it on the real
//! clock and ptys (`world_loop`), the deterministic harness on virtual time.

use lightseek_bus::payload::GroundTruth;
use lightseek_bus::{Health, HealthState};
use lightseek_emu::{EmuError, FakeSensor, LightFaults, MotorDevice, MotorFaults, MotorTruth, PresentWheels};
use lightseek_runtime::Wake;
use lightseek_tb3::{MotorKind, WheelSpeeds};
use lightseek_world::{Plant, PlantCommand, World};
use tracing::{info, warn};

use crate::config::{Config, SensorSource};
use crate::faults::{FaultClock, FaultKind, FaultPlan};
use crate::health::{SimCounters, record};
use crate::light_port::{LightPort, LightStats};
use crate::motor::{MotorPort, MotorStats};
use crate::scenario::{self, ScenarioError};

pub use crate::ports::WorldPorts;

/// Loop period (also the physics step).
pub const PERIOD_NS: u64 = 1_000_000;
/// Physics steps between ground-truth records (100 Hz).
pub const TRUTH_EVERY_STEPS: u64 = 10;
/// Between two Health records.
pub const HEALTH_PERIOD_NS: u64 = 1_000_000_000;
/// Steps one iteration may take to catch up after a stall.
const MAX_CATCH_UP_STEPS: u64 = 100;
const NS_PER_SEC: u64 = 1_000_000_000;

/// What sends the light port's bytes.
#[derive(Debug, Clone)]
pub enum LightSource {
    /// The fake sensor formats the world's readings.
    Fake(Box<FakeSensor>),
    /// The emulated board ([`WorldPorts::board`]) runs a sketch; `garbage_seed` seeds the
    /// `garbage` fault's bytes.
    Board {
        /// Seed of the garbage bytes (made odd).
        garbage_seed: u64,
    },
}

/// Everything the loop needs, checked.
#[derive(Debug, Clone)]
pub struct WorldSettings {
    /// The world at t = 0.
    pub world: World,
    /// The motor device emulated.
    pub motor: MotorKind,
    /// What sends the light lines.
    pub light: LightSource,
    /// The fault schedule (seconds of world time).
    pub faults: FaultPlan,
    /// Run length; none runs until stopped.
    pub duration_s: Option<f64>,
}

impl WorldSettings {
    /// The settings `config` describes: its preset's world (seed and heading replaced), the
    /// fake sensor at the preset's rate, or the board when a firmware sensor is configured.
    ///
    /// # Errors
    /// The preset cannot drive the simulator.
    pub fn from_config(config: &Config) -> Result<Self, ScenarioError> {
        let scenario = scenario::build(&config.preset, config.seed, config.start_heading_rad)?;
        let light = match config.sensor {
            SensorSource::Fake => {
                LightSource::Fake(Box::new(FakeSensor::new(scenario.sensor_rate_hz, 0.0, scenario.seed)))
            }
            SensorSource::Firmware(_) => LightSource::Board { garbage_seed: config.seed.unwrap_or(1) },
        };
        Ok(Self {
            world: scenario.world,
            motor: config.motor,
            light,
            faults: config.faults.clone(),
            duration_s: config.duration_s,
        })
    }
}

/// What a finished run did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunSummary {
    /// The counters the Health record carried last.
    pub counters: SimCounters,
    /// Light lines dropped (no reader, full pty, no line form).
    pub lines_dropped: u64,
    /// Loop iterations that missed their deadline by more than a period.
    pub overruns: u64,
}

/// What the host does after a poll.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldPoll {
    /// Poll again as the wake says: at the next step's deadline, or at once when the motor
    /// host writes.
    Wait(Wake),
    /// The run is over (its duration passed, or [`WorldNode::request_stop`]): call
    /// [`WorldNode::stop`].
    Done,
}

/// Why the loop had to stop.
#[derive(Debug)]
pub enum WorldError<E> {
    /// A port failed (a link, the board, a log, the bus).
    Ports(E),
    /// The emulated motor device (a bug: its control table refused its own item).
    Emu(EmuError),
}

impl<E: std::fmt::Display> std::fmt::Display for WorldError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WorldError::Ports(e) => e.fmt(f),
            WorldError::Emu(e) => write!(f, "motor emulator: {e}"),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for WorldError<E> {}

impl<E> From<EmuError> for WorldError<E> {
    fn from(e: EmuError) -> Self {
        WorldError::Emu(e)
    }
}

/// Where the loop is between two polls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The next poll steps the world.
    Step,
    /// Waiting for the deadline; motor bytes are answered as they come.
    Between,
    /// Done; only [`WorldNode::stop`] is left.
    Finished,
}

/// The world loop: the world, its two devices, the fault clock and the loop's schedule.
#[derive(Debug)]
pub struct WorldNode {
    start_ns: u64,
    world: World,
    light: LightPort,
    motor: MotorPort,
    faults: FaultClock,
    counters: SimCounters,
    device_errors_logged: u64,
    duration_steps: Option<u64>,
    /// The deadline the loop waits for between steps.
    deadline_ns: u64,
    next_health_ns: u64,
    overruns: u64,
    phase: Phase,
    started: bool,
    stop_requested: bool,
}

fn ports_err<E>(e: E) -> WorldError<E> {
    WorldError::Ports(e)
}

impl WorldNode {
    /// The world at t = 0 at `now_ns` (the host's clock), the motor device booted then.
    ///
    /// # Errors
    /// The emulated motor device cannot boot (a bug in its control table).
    pub fn new(settings: WorldSettings, now_ns: u64) -> Result<Self, EmuError> {
        let light = match settings.light {
            LightSource::Fake(sensor) => LightPort::new(*sensor),
            LightSource::Board { garbage_seed } => LightPort::board(garbage_seed),
        };
        let motor = MotorPort::new(lightseek_emu::boot(settings.motor, now_ns)?);
        let duration_steps = settings.duration_s.map(|d| (d * NS_PER_SEC as f64 / PERIOD_NS as f64).round() as u64);
        Ok(Self {
            start_ns: now_ns,
            world: settings.world,
            light,
            motor,
            faults: FaultClock::new(settings.faults),
            counters: SimCounters::default(),
            device_errors_logged: 0,
            duration_steps,
            deadline_ns: now_ns + PERIOD_NS,
            next_health_ns: now_ns + HEALTH_PERIOD_NS,
            overruns: 0,
            phase: Phase::Step,
            started: false,
            stop_requested: false,
        })
    }

    /// Announces the run: the first Health record (Running, stamped with the ports' clock).
    /// [`Self::poll`] does it itself if not done yet; the binary calls it before telling the
    /// service manager it is ready.
    ///
    /// # Errors
    /// The port failed.
    pub fn start<P: WorldPorts>(&mut self, ports: &mut P) -> Result<(), WorldError<P::Error>> {
        if !self.started {
            self.started = true;
            let t_ns = ports.now_ns();
            ports.send_health(&record(HealthState::Running, true, t_ns, &self.counters)).map_err(ports_err)?;
        }
        Ok(())
    }

    /// Ends the run after the next step (a shutdown signal).
    pub fn request_stop(&mut self) {
        self.stop_requested = true;
    }

    /// One pass at `now_ns`. At or past the deadline: the motor host is served, the world
    /// steps up to `now_ns` (at most 100 steps), ground truth goes out every 10th step, the
    /// light link is written, Health once a second; then the next deadline is a period on
    /// (a period from the iteration's end, by the ports' clock, if the iteration ended more
    /// than a period late: an overrun). Before the deadline (motor bytes came): only the
    /// motor host is served. Returns the wake: the deadline or the motor host's next write.
    ///
    /// # Errors
    /// A port failed or the motor emulator refused its own table; the run ends.
    pub fn poll<P: WorldPorts>(&mut self, now_ns: u64, ports: &mut P) -> Result<WorldPoll, WorldError<P::Error>> {
        self.start(ports)?;
        match self.phase {
            Phase::Finished => return Ok(WorldPoll::Done),
            Phase::Between if now_ns < self.deadline_ns => {
                // A real device answers within microseconds, not at the next millisecond.
                self.serve_motor(now_ns, ports)?;
                self.log_timing(ports)?;
                return Ok(WorldPoll::Wait(Wake::at_or_input(self.deadline_ns)));
            }
            Phase::Between => {
                self.deadline_ns += PERIOD_NS;
                self.phase = Phase::Step;
            }
            Phase::Step => {}
        }
        self.iterate(now_ns, ports)?;
        let done = self.duration_steps.is_some_and(|n| self.world.steps() >= n);
        if self.stop_requested || done {
            self.phase = Phase::Finished;
            return Ok(WorldPoll::Done);
        }
        let end_ns = ports.now_ns();
        if end_ns > self.deadline_ns + PERIOD_NS {
            self.overruns += 1;
            self.deadline_ns = end_ns + PERIOD_NS;
        }
        self.phase = Phase::Between;
        Ok(WorldPoll::Wait(Wake::at_or_input(self.deadline_ns)))
    }

    /// The shutdown sequence at `now_ns`: the last Health record (Stopping), the logs
    /// flushed; what the run did.
    ///
    /// # Errors
    /// The port failed.
    pub fn stop<P: WorldPorts>(&mut self, now_ns: u64, ports: &mut P) -> Result<RunSummary, WorldError<P::Error>> {
        self.phase = Phase::Finished;
        let health = record(HealthState::Stopping, self.light.plugged(), now_ns, &self.counters);
        ports.send_health(&health).map_err(ports_err)?;
        ports.flush_logs().map_err(ports_err)?;
        Ok(self.summary())
    }

    /// What the run did so far.
    pub fn summary(&self) -> RunSummary {
        RunSummary { counters: self.counters, lines_dropped: self.light.stats().lines_dropped, overruns: self.overruns }
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The light port's counters.
    pub fn light_stats(&self) -> LightStats {
        self.light.stats()
    }

    /// The motor port's counters.
    pub fn motor_stats(&self) -> MotorStats {
        self.motor.stats()
    }

    /// True unless a `disconnect` fault has the light port unplugged.
    pub fn light_plugged(&self) -> bool {
        self.light.plugged()
    }

    /// The wheel speeds the emulated device applies now (after its own clamp and watchdogs):
    /// what reaches the motors, for a judge such as the harness's fault exploration.
    pub fn motor_command(&self) -> WheelSpeeds {
        self.motor.device().wheel_command()
    }

    /// The device's command in force and whether a watchdog or torque-off holds it at zero.
    pub fn motor_truth(&self) -> MotorTruth {
        self.motor.device().truth()
    }

    /// The next step's deadline.
    pub fn deadline_ns(&self) -> u64 {
        self.deadline_ns
    }

    /// One loop iteration at `now_ns`.
    fn iterate<P: WorldPorts>(&mut self, now_ns: u64, ports: &mut P) -> Result<(), WorldError<P::Error>> {
        self.serve_motor(now_ns, ports)?;
        let target_steps = now_ns.saturating_sub(self.start_ns) / PERIOD_NS;
        let mut taken = 0;
        while self.world.steps() < target_steps && taken < MAX_CATCH_UP_STEPS {
            taken += 1;
            self.step(now_ns, ports)?;
            if self.world.steps().is_multiple_of(TRUTH_EVERY_STEPS) {
                ports.send_truth(&self.truth_row()).map_err(ports_err)?;
            }
        }
        self.light.service(ports).map_err(ports_err)?;
        self.log_timing(ports)?;

        let c = &mut self.counters;
        c.world_steps = self.world.steps();
        c.sensor_lines_sent = self.light.stats().lines_sent;
        c.dxl_packets = self.motor.stats().packets;
        c.dxl_crc_errors = self.motor.crc_errors();
        c.heartbeat_timeouts = self.motor.device().watchdog_events();
        if now_ns >= self.next_health_ns {
            self.next_health_ns += HEALTH_PERIOD_NS;
            ports.send_health(&self.health(now_ns)).map_err(ports_err)?;
            ports.flush_logs().map_err(ports_err)?;
            ports.keep_alive();
        }
        Ok(())
    }

    fn health(&self, t_ns: u64) -> Health {
        record(HealthState::Running, self.light.plugged(), t_ns, &self.counters)
    }

    /// Moves the ports' line-written and command-received times to the timing log.
    fn log_timing<P: WorldPorts>(&mut self, ports: &mut P) -> Result<(), WorldError<P::Error>> {
        for (seq, t_ns) in self.light.take_written() {
            ports.line_written(seq, t_ns).map_err(ports_err)?;
        }
        for t_ns in self.motor.take_command_arrivals() {
            ports.command_received(t_ns).map_err(ports_err)?;
        }
        Ok(())
    }

    /// Serves the motor host once; an instruction the device could not answer is logged (the
    /// first one, then every thousandth) and counted, and the run goes on.
    fn serve_motor<P: WorldPorts>(&mut self, now_ns: u64, ports: &mut P) -> Result<usize, WorldError<P::Error>> {
        let faults = motor_faults(&self.faults, self.world.time_s());
        let (read, error) = self.motor.service(now_ns, faults, ports).map_err(ports_err)?;
        if let Some(e) = error {
            let count = self.motor.stats().device_errors;
            if self.device_errors_logged == 0 || count >= self.device_errors_logged + 1000 {
                warn!(count, "motor emulator left an instruction unanswered: {e}");
                self.device_errors_logged = count;
            }
        }
        Ok(read)
    }

    /// One physics step at world time `t`: faults starting now, the device's watchdogs, the
    /// plant under the device's wheel command, the sensor's reading, the device's encoders.
    fn step<P: WorldPorts>(&mut self, now_ns: u64, ports: &mut P) -> Result<(), WorldError<P::Error>> {
        let t_s = self.world.time_s();
        while let Some(fault) = self.faults.starting(t_s) {
            self.counters.faults_injected += 1;
            info!(kind = %fault.kind, t_s = fault.start_s, duration_s = fault.duration_s, "fault injected");
            match fault.kind {
                FaultKind::Reset => self.light.reboot(t_s, ports).map_err(ports_err)?,
                FaultKind::Disconnect => self.light.unplug(ports).map_err(ports_err)?,
                _ => {}
            }
        }
        if !self.light.plugged() && !self.faults.plan().active(FaultKind::Disconnect, t_s) {
            self.light.replug(t_s, ports).map_err(ports_err)?;
            info!(t_s, "light port replugged");
        }
        let device = self.motor.device_mut();
        device.tick(now_ns)?;
        let wheels = device.wheel_command();
        let command = PlantCommand::Wheels { left_radps: wheels.left_radps, right_radps: wheels.right_radps };
        let reading = self.world.step(command).ok().flatten();
        let world = &self.world;
        self.light.on_world_light(ports, || world.ground_truth().true_light).map_err(ports_err)?;
        if let Some(reading) = reading {
            let faults = light_faults(&self.faults, reading.t_measured_s);
            self.light.on_reading(reading.t_measured_s, reading.value, faults, ports).map_err(ports_err)?;
        }
        if let Plant::Tb3(plant) = self.world.plant() {
            self.motor.device_mut().update_present(present_wheels(plant))?;
        }
        Ok(())
    }

    fn truth_row(&self) -> GroundTruth {
        let g = self.world.ground_truth();
        let (wheel_l, wheel_r) = match self.world.plant() {
            Plant::Tb3(p) => p.wheel_speeds_radps(),
            Plant::Holonomic(_) => (0.0, 0.0),
        };
        let m = self.motor.device().truth();
        GroundTruth {
            seq: 0,
            t_ns: self.start_ns + self.world.steps() * PERIOD_NS,
            t_s: g.t_s,
            x_m: g.sensor_point.x,
            y_m: g.sensor_point.y,
            theta_rad: g.pose.theta_rad,
            src_x_m: g.source.x,
            src_y_m: g.source.y,
            light: g.true_light,
            cmd_v_mps: m.command.linear_mps,
            cmd_w_radps: m.command.angular_radps,
            wheel_l_radps: wheel_l,
            wheel_r_radps: wheel_r,
            motor_zeroed: u32::from(m.zeroed),
            _pad: 0,
        }
    }
}

fn motor_faults(faults: &FaultClock, t_s: f64) -> MotorFaults {
    let plan = faults.plan();
    MotorFaults {
        bad_crc: plan.active(FaultKind::MotorCrc, t_s),
        silent: plan.active(FaultKind::MotorSilent, t_s),
        wrong_id: plan.active(FaultKind::MotorWrongId, t_s),
        status_error: plan.active(FaultKind::MotorStatusError, t_s),
    }
}

fn light_faults(faults: &FaultClock, t_s: f64) -> LightFaults {
    let plan = faults.plan();
    LightFaults {
        garbage: plan.active(FaultKind::Garbage, t_s),
        drop: plan.active(FaultKind::Drop, t_s),
        freeze: plan.active(FaultKind::Freeze, t_s),
        nan: plan.active(FaultKind::Nan, t_s),
    }
}

/// The plant's encoders and wheel speeds as the device's present items hold them.
fn present_wheels(plant: &lightseek_world::Tb3Plant) -> PresentWheels {
    let (left_velocity_raw, right_velocity_raw) = plant.present_velocity_raw();
    let (left_ticks, right_ticks) = plant.encoder_ticks();
    PresentWheels { left_ticks, right_ticks, left_velocity_raw, right_velocity_raw }
}
