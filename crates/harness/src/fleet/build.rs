//! Each robot's whole stack from the scenario and the fleet file: the scenario's controller,
//! sensor and field (the field is the fleet's shared one, seen through the robot's sensor
//! calibration), the robot's true start and wheels (the measured start plus its drawn
//! error), and its own seeds.

use lightseek_fleet::LinkParams;
use lightseek_sim::Preset;
use lightseek_world::fleet::{FleetConfig, OdometryError, SensorCalibration, SharedFrame};
use lightseek_world::{PlantConfig, Pose, PoseReference};

use crate::mission::{MissionError, MissionOptions, stack_config};
use crate::stack::StackConfig;

/// One robot of a fleet, ready to start.
#[derive(Debug, Clone)]
pub struct RobotSetup {
    /// The robot's id (its fleet messages will carry it).
    pub id: u16,
    /// Its whole stack: its own bus, serial lines, devices and world.
    pub stack: StackConfig,
    /// Where its odometry's origin is in the shared frame: the measured start.
    pub frame: SharedFrame,
    /// What its world gets wrong about its wheels and start on purpose.
    pub error: OdometryError,
    /// How its sensor misreads the light.
    pub calibration: SensorCalibration,
    /// What its fleet link is told (id, measured start, the error bounds of the fleet file).
    pub link: LinkParams,
}

/// One robot as a test or a fleet file describes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSpec {
    /// Its id.
    pub id: u16,
    /// Its measured start: axle midpoint, shared frame.
    pub measured: Pose,
    /// Its wheel-radius and start errors.
    pub error: OdometryError,
    /// Its sensor's gain and offset.
    pub calibration: SensorCalibration,
    /// Its sensor-noise seed.
    pub sensor_seed: u64,
    /// Its latency seed.
    pub stack_seed: u64,
    /// The room's ambient-drift seed, one for the whole fleet; none: the robot's own (drawn
    /// from its sensor seed, as a lone robot's is).
    pub drift_seed: Option<u64>,
}

impl RobotSpec {
    /// A perfect robot at `measured` with the given seeds.
    pub fn exact(id: u16, measured: Pose, sensor_seed: u64, stack_seed: u64) -> Self {
        RobotSpec {
            id,
            measured,
            error: OdometryError::NONE,
            calibration: SensorCalibration::NONE,
            sensor_seed,
            stack_seed,
            drift_seed: None,
        }
    }
}

/// SplitMix64's finaliser: spreads a fleet seed, a robot id and a purpose into one seed.
fn mix(seed: u64, id: u16, purpose: u64) -> u64 {
    let mut z = seed ^ (u64::from(id) << 32) ^ purpose.wrapping_mul(0xD6E8_FEB8_6659_FD93);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Robot `id`'s sensor-noise seed in a fleet seeded `seed`.
pub fn sensor_seed(seed: u64, id: u16) -> u64 {
    mix(seed, id, 1)
}

/// Robot `id`'s latency seed in a fleet seeded `seed`.
pub fn stack_seed(seed: u64, id: u16) -> u64 {
    mix(seed, id, 2)
}

/// The room's ambient-drift seed in a fleet seeded `seed` (id 0 is no robot's).
pub fn room_drift_seed(seed: u64) -> u64 {
    mix(seed, 0, 3)
}

/// Robot `spec` on `preset` (already prepared: duration, design, field). `mission` gives the
/// latencies, faults and motor; its `stack_seed` is replaced by the robot's.
///
/// # Errors
/// The preset is not a TB3, or a process refuses its configuration.
pub fn robot_setup(preset: &Preset, spec: &RobotSpec, mission: &MissionOptions) -> Result<RobotSetup, MissionError> {
    let RobotSpec { id, measured, error, calibration, sensor_seed, stack_seed, drift_seed } = *spec;
    let mut p = preset.clone();
    let PlantConfig::Tb3 { params, .. } = p.world.plant else {
        return Err(p.invalid("world.plant.kind", "a fleet is of TB3s: the full stack drives wheels".into()).into());
    };
    let start = error.true_start(&measured);
    p.world.plant = PlantConfig::Tb3 {
        x_m: start.x_m,
        y_m: start.y_m,
        theta_rad: start.theta_rad,
        reference: PoseReference::Axle,
        params: error.true_params(&params),
    };
    p.world.field = calibration.seen_field(&p.world.field);
    p.world.sensor.seed = sensor_seed;
    if drift_seed.is_some() {
        p.world.sensor.drift_seed = drift_seed;
    }
    let mission = MissionOptions { stack_seed, ..mission.clone() };
    let stack = stack_config(&p, &mission)?;
    let mut link = LinkParams::new(id, measured);
    link.sensor_offset_m = params.sensor_offset_m;
    // The bounds a user states for the tape, the protractor and the wheels: the magnitudes
    // of what the world gets wrong.
    link.start_position_error_m = error.start_dx_m.hypot(error.start_dy_m);
    link.start_heading_error_rad = error.start_dheading_rad.abs();
    link.wheel_radius_error = (error.wheel_radius_scale - 1.0).abs();
    Ok(RobotSetup { id, stack, frame: SharedFrame::new(measured), error, calibration, link })
}

/// Every robot of `fleet` on `preset` (already prepared; the fleet's duration, if any,
/// replaces the preset's): measured starts from the file, errors and calibrations drawn from
/// the fleet's seed and each id, seeds from both, one ambient drift for the room.
///
/// # Errors
/// The fleet file breaks a rule for this preset's sensor offset, the preset is not a TB3, or a
/// process refuses its configuration.
pub fn fleet_setups(
    preset: &Preset,
    fleet: &FleetConfig,
    mission: &MissionOptions,
) -> Result<Vec<RobotSetup>, MissionError> {
    let PlantConfig::Tb3 { params, .. } = preset.world.plant else {
        return Err(preset
            .invalid("world.plant.kind", "a fleet is of TB3s: the full stack drives wheels".into())
            .into());
    };
    fleet
        .validate(params.sensor_offset_m)
        .map_err(|e| MissionError::Config { process: "fleet", message: e.to_string() })?;
    let mut preset = preset.clone();
    if let Some(d) = fleet.duration_s {
        preset.duration_s = d;
    }
    let e = fleet.sim_error;
    fleet
        .robots
        .iter()
        .map(|r| {
            let spec = RobotSpec {
                id: r.id,
                measured: r.axle_pose(params.sensor_offset_m),
                error: OdometryError::draw(e.wheel_radius, e.start_heading_rad, e.start_position_m, fleet.seed, r.id),
                calibration: SensorCalibration::draw(e.sensor_gain, e.sensor_offset_lx, fleet.seed, r.id),
                sensor_seed: sensor_seed(fleet.seed, r.id),
                stack_seed: stack_seed(fleet.seed, r.id),
                drift_seed: Some(room_drift_seed(fleet.seed)),
            };
            robot_setup(&preset, &spec, mission)
        })
        .collect()
}
