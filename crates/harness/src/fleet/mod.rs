//! A fleet in one field: N robots, each its own whole [`Stack`] (its own in-memory bus,
//! serial lines, emulated sensor and motor device, and world holding the fleet's one light
//! field, seen through its own sensor's calibration), stepped in one virtual-time order. Nothing passes between two robots' stacks: what
//! robots learn of each other will come only through the link (issue 26), so one robot alone
//! is today's harness exactly. The fleet judges from outside: each robot's shared-frame pose
//! against its truth, and the separation between robots (docs/fleet.md).
//!
//! - [`build`]: each robot's stack from the scenario and the fleet file;
//! - [`file`](mod@file): fleet files by name (`presets/fleet/`) or path;
//! - [`truth`]: the separation judged at common physics steps.

pub mod build;
pub mod file;
pub mod link;
pub mod matrix;
pub mod truth;

use lightseek_world::Pose;
use lightseek_world::fleet::{OdometryError, SensorCalibration, Separation, SharedFrame};

pub use build::{RobotSetup, RobotSpec, fleet_setups, robot_setup, room_drift_seed, sensor_seed, stack_seed};
pub use file::{FleetFileError, load_fleet};
pub use link::{LinkCut, LinkOptions, Network};
pub use truth::{ARRIVAL_RADIUS_M, FleetTruth};

use crate::agenda::Agenda;
use crate::stack::{Proc, Stack, StackError};

/// One robot of a running fleet.
#[derive(Debug)]
pub struct FleetRobot {
    id: u16,
    stack: Stack,
    frame: SharedFrame,
    error: OdometryError,
    calibration: SensorCalibration,
}

impl FleetRobot {
    /// The robot's id.
    pub fn id(&self) -> u16 {
        self.id
    }

    /// Its whole stack (its bus, its processes, its world).
    pub fn stack(&self) -> &Stack {
        &self.stack
    }

    /// Its whole stack, to kill or stop a process or inject a fault (through
    /// [`Fleet::with_robot`], which books its next poll again).
    pub fn stack_mut(&mut self) -> &mut Stack {
        &mut self.stack
    }

    /// Where its odometry's origin is in the shared frame.
    pub fn frame(&self) -> &SharedFrame {
        &self.frame
    }

    /// What its world gets wrong about its wheels and start.
    pub fn error(&self) -> &OdometryError {
        &self.error
    }

    /// How its sensor misreads the light.
    pub fn calibration(&self) -> &SensorCalibration {
        &self.calibration
    }

    /// The axle pose its odometry believes, in its own frame (`None` while lightseekd is
    /// down or has had no wheel state).
    pub fn odometry_pose(&self) -> Option<Pose> {
        self.stack.daemon()?.node().daemon_loop().control().odometry_pose()
    }

    /// The axle pose its odometry believes, in the shared frame: what a fleet message
    /// would carry.
    pub fn shared_pose(&self) -> Option<Pose> {
        self.odometry_pose().map(|p| self.frame.to_shared(&p))
    }

    /// Where its axle really is.
    pub fn true_pose(&self) -> Pose {
        self.stack.world().node().world().plant().pose()
    }
}

/// N robots' stacks in one virtual-time order.
#[derive(Debug)]
pub struct Fleet {
    robots: Vec<FleetRobot>,
    /// Robot `i` polls as participant `i`, its link as `robots.len() + i`.
    agenda: Agenda,
    truth: FleetTruth,
    /// The fleet links and the network between them; `None`: nothing passes between robots.
    network: Option<Network>,
}

impl Fleet {
    /// Every robot's stack started at the harness's start time.
    ///
    /// # Errors
    /// An emulated motor device cannot boot.
    pub fn new(setups: Vec<RobotSetup>) -> Result<Self, StackError> {
        Self::build(setups, None)
    }

    /// Every robot's stack and its fleet link ([`link`]) on the network `options` describes.
    ///
    /// # Errors
    /// An emulated motor device cannot boot.
    pub fn linked(setups: Vec<RobotSetup>, options: LinkOptions) -> Result<Self, StackError> {
        Self::build(setups, Some(options))
    }

    fn build(setups: Vec<RobotSetup>, link: Option<LinkOptions>) -> Result<Self, StackError> {
        let dt_s = setups.first().map_or(lightseek_world::DEFAULT_DT_S, |s| s.stack.world.world.dt_s());
        let mut robots = Vec::with_capacity(setups.len());
        let mut params = Vec::with_capacity(setups.len());
        for s in setups {
            let stack = Stack::new(s.stack)?;
            params.push((s.link, stack.bus().clone()));
            robots.push(FleetRobot { id: s.id, stack, frame: s.frame, error: s.error, calibration: s.calibration });
        }
        let n = robots.len();
        let start_ns = robots.first().map_or(0, |r| r.stack.now_ns());
        let network = link.map(|o| Network::new(&params, o, start_ns));
        let mut fleet = Fleet { agenda: Agenda::new(2 * n), truth: FleetTruth::new(n, dt_s), robots, network };
        for i in 0..n {
            fleet.book(i);
            fleet.observe(i);
            fleet.book_link(i);
        }
        Ok(fleet)
    }

    /// The robots, in the order they were given.
    pub fn robots(&self) -> &[FleetRobot] {
        &self.robots
    }

    /// Runs `f` on robot `i` (to kill, stop or start a process, hold a topic, pull a
    /// cable), then books the robot's next poll again, which `f` may have moved.
    pub fn with_robot<R>(&mut self, i: usize, f: impl FnOnce(&mut FleetRobot) -> R) -> Option<R> {
        let out = f(self.robots.get_mut(i)?);
        self.book(i);
        Some(out)
    }

    /// Minimum distances and contacts so far.
    pub fn separation(&self) -> &Separation {
        self.truth.separation()
    }

    /// Arrival at the lamp so far: per robot and the first.
    pub fn truth(&self) -> &FleetTruth {
        &self.truth
    }

    /// The earliest poll due of any robot (none once every run is over).
    pub fn next_ns(&mut self) -> Option<u64> {
        self.agenda.peek_ns()
    }

    /// Runs the next poll due of any robot (ties: the robot booked first); which robot and process
    /// ran, or `None` once every robot's run is over.
    ///
    /// # Errors
    /// An emulator bug.
    pub fn step(&mut self) -> Result<Option<(usize, Proc)>, StackError> {
        let n = self.robots.len();
        while let Some((t_ns, i)) = self.agenda.pop() {
            if i >= n {
                let r = i - n;
                if let (Some(net), Some(robot)) = (&mut self.network, self.robots.get(r)) {
                    net.poll(r, t_ns, robot.stack.bus());
                }
                self.book_link(r);
                continue;
            }
            let Some(robot) = self.robots.get_mut(i) else { continue };
            let ran = robot.stack.step()?;
            self.book(i);
            self.observe(i);
            if let Some(p) = ran {
                return Ok(Some((i, p)));
            }
        }
        Ok(None)
    }

    /// Runs every poll due up to `t_ns` (virtual), or until every run is over.
    ///
    /// # Errors
    /// An emulator bug.
    pub fn run_until(&mut self, t_ns: u64) -> Result<(), StackError> {
        while self.next_ns().is_some_and(|n| n <= t_ns) {
            self.step()?;
        }
        Ok(())
    }

    /// The links and the network, if the fleet was built [`linked`](Self::linked).
    pub fn network(&self) -> Option<&Network> {
        self.network.as_ref()
    }

    /// Books robot `i`'s link's next poll.
    fn book_link(&mut self, i: usize) {
        let n = self.robots.len();
        // A link runs as long as its robot's run does.
        let running = self.robots.get_mut(i).is_some_and(|r| r.stack.next_ns().is_some());
        match self.network.as_ref().and_then(|net| net.next_ns(i)).filter(|_| running) {
            Some(t) => self.agenda.set(n + i, t),
            None => self.agenda.cancel(n + i),
        }
    }

    /// Books robot `i`'s next poll (or takes it off once its run is over).
    fn book(&mut self, i: usize) {
        match self.robots.get_mut(i).and_then(|r| r.stack.next_ns()) {
            Some(t) => self.agenda.set(i, t),
            None => self.agenda.cancel(i),
        }
    }

    fn observe(&mut self, i: usize) {
        if let Some(r) = self.robots.get(i) {
            self.truth.observe(i, r.stack.world().node().world());
        }
    }
}
