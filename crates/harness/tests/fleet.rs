//! A fleet in one field on the harness: one robot is today's harness byte for byte; three
//! robots far apart each run exactly as alone; a three-robot run is a function of its seed;
//! the separation judged at 1 kHz agrees with the worlds' 100 Hz ground truth and catches
//! contacts; the fleet file places robots and draws their errors; and how far two robots'
//! shared frames drift apart with 2 % wheels over 60 s (docs/fleet.md, "Drift").
#![allow(clippy::unwrap_used, clippy::expect_used)] // a panic is the test's failure report

use std::f64::consts::PI;

use lightseek_bus::payload::GroundTruth;
use lightseek_bus::{EscTelemetry, WheelCommand};
use lightseek_harness::fleet::{Fleet, RobotSetup, RobotSpec, fleet_setups, load_fleet, robot_setup, room_drift_seed};
use lightseek_harness::mem_bus::MemSubscriber;
use lightseek_harness::mission::{MissionOptions, prepared, stack_config};
use lightseek_harness::stack::{LatencyKind, Stack, StackConfig};
use lightseek_harness::{Proc, SharedBus};
use lightseek_sim::{Preset, RunOptions};
use lightseek_world::fleet::{DriftBound, OdometryError, SensorCalibration, SharedFrame};
use lightseek_world::{Field, Plant, Pose, SourcePath, Waypoint, WaypointMode};

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn tb3(duration_s: f64) -> Preset {
    prepared(&Preset::load("tb3").unwrap(), &RunOptions { duration_s: Some(duration_s), ..RunOptions::default() })
}

fn mission() -> MissionOptions {
    MissionOptions { latency: LatencyKind::Measured, ..MissionOptions::default() }
}

/// What a recorder of one robot's bus sees: every command, telemetry and truth record.
struct Transcript {
    subs: (MemSubscriber<WheelCommand>, MemSubscriber<EscTelemetry>, MemSubscriber<GroundTruth>),
    bytes: Vec<u8>,
}

impl Transcript {
    fn on(bus: &SharedBus) -> Self {
        let mut b = bus.borrow_mut();
        let subs = (b.wheel_cmd.subscribe_with_buffer(64), b.telemetry.subscribe(), b.ground_truth.subscribe());
        Transcript { subs, bytes: Vec::new() }
    }

    fn drain(&mut self, bus: &SharedBus, now_ns: u64) {
        let mut b = bus.borrow_mut();
        let mut cmds = [WheelCommand::zeroed(); 64];
        let n = b.wheel_cmd.drain_into(self.subs.0, now_ns, &mut cmds).kept;
        cmds[..n].iter().for_each(|c| self.bytes.extend(format!("{c:?}").bytes()));
        let mut tels = [EscTelemetry::zeroed(); 64];
        let n = b.telemetry.drain_into(self.subs.1, now_ns, &mut tels).kept;
        tels[..n].iter().for_each(|t| self.bytes.extend(format!("{t:?}").bytes()));
        let mut truths = [GroundTruth::zeroed(); 64];
        let n = b.ground_truth.drain_into(self.subs.2, now_ns, &mut truths).kept;
        truths[..n].iter().for_each(|t| self.bytes.extend(format!("{t:?}").bytes()));
    }
}

fn solo(cfg: StackConfig) -> Vec<u8> {
    let mut stack = Stack::new(cfg).unwrap();
    let mut t = Transcript::on(stack.bus());
    while stack.step().unwrap().is_some() {
        t.drain(stack.bus(), stack.now_ns());
    }
    t.bytes
}

fn fleet_transcripts(fleet: &mut Fleet) -> Vec<Vec<u8>> {
    let mut ts: Vec<_> = fleet.robots().iter().map(|r| Transcript::on(r.stack().bus())).collect();
    while let Some((i, _)) = fleet.step().unwrap() {
        let s = fleet.robots()[i].stack();
        ts[i].drain(s.bus(), s.now_ns());
    }
    ts.into_iter().map(|t| t.bytes).collect()
}

#[test]
fn one_robot_is_todays_harness_exactly() {
    let cfg = stack_config(&tb3(10.0), &MissionOptions { stack_seed: 7, ..mission() }).unwrap();
    let alone = solo(cfg.clone());
    assert!(alone.len() > 100_000, "a 10 s run publishes ~3000 samples ({} bytes)", alone.len());
    let setup = RobotSetup {
        id: 1,
        stack: cfg,
        frame: SharedFrame::new(Pose::default()),
        error: OdometryError::NONE,
        calibration: SensorCalibration::NONE,
        link: lightseek_fleet::LinkParams::new(1, Pose::default()),
    };
    let mut fleet = Fleet::new(vec![setup]).unwrap();
    assert_eq!(fleet_transcripts(&mut fleet), vec![alone]);
}

/// Three robots 2 m from the lamp, 120 degrees apart (sensor points 3.46 m apart), each
/// facing the lamp with its own errors and seeds.
fn far_apart(preset: &Preset) -> Vec<RobotSetup> {
    (0..3_u16)
        .map(|k| {
            let bearing = 2.0 * PI * f64::from(k) / 3.0;
            let measured = Pose::new(2.1 * bearing.cos(), 2.1 * bearing.sin(), bearing + PI);
            let error = OdometryError::draw(0.02, 0.05, 0.02, 5, k + 1);
            let spec = RobotSpec { error, ..RobotSpec::exact(k + 1, measured, 100 + u64::from(k), 200 + u64::from(k)) };
            robot_setup(preset, &spec, &mission()).unwrap()
        })
        .collect()
}

#[test]
fn three_robots_far_apart_each_run_exactly_as_alone() {
    let preset = tb3(10.0);
    let setups = far_apart(&preset);
    let alone: Vec<_> = setups.iter().map(|s| solo(s.stack.clone())).collect();
    let mut fleet = Fleet::new(setups).unwrap();
    let together = fleet_transcripts(&mut fleet);
    for (i, (a, t)) in alone.iter().zip(&together).enumerate() {
        assert!(a.len() > 100_000, "robot {i}: {} bytes", a.len());
        assert!(a == t, "robot {i} in the fleet differs from its solo run");
    }
    assert_ne!(together[0], together[1]);
    let m = fleet.separation().min_sensor().unwrap();
    // They start 3.46 m apart and close in on the lamp for 10 s: still far apart.
    assert!(m.distance_m > 1.0 && m.distance_m < 3.47, "{m:?}");
    assert_eq!(fleet.separation().contacts(), 0);
    assert!(fleet.separation().instants() >= 9_900, "{} of 10 000 steps judged", fleet.separation().instants());
}

#[test]
fn a_three_robot_run_is_a_function_of_its_seed() {
    let run = |seed: u64| {
        let mut file = load_fleet("line-3").unwrap();
        file.seed = seed;
        file.duration_s = Some(8.0);
        let mut fleet = Fleet::new(fleet_setups(&tb3(8.0), &file, &mission()).unwrap()).unwrap();
        fleet_transcripts(&mut fleet).concat()
    };
    let a = run(1);
    assert!(a.len() > 3 * 80_000, "{} bytes", a.len());
    assert_eq!(a, run(1));
    assert_ne!(a, run(2));
}

#[test]
fn the_fleet_file_places_each_robot_and_draws_its_errors() {
    let file = load_fleet("line-3").unwrap();
    let setups = fleet_setups(&tb3(60.0), &file, &mission()).unwrap();
    assert_eq!(setups.iter().map(|s| s.id).collect::<Vec<_>>(), [1, 2, 3]);
    for (s, r) in setups.iter().zip(&file.robots) {
        // The frame's origin is the measured axle: 0.10 m behind the measured sensor, facing -x.
        let o = s.frame.origin();
        assert!((o.x_m - (r.x_m + 0.10)).abs() < 1e-12 && (o.y_m - r.y_m).abs() < 1e-12, "{o:?}");
        assert!((o.theta_rad - PI).abs() < 1e-12);
        let Plant::Tb3(plant) = s.stack.world.world.plant() else { panic!("a TB3") };
        let p = plant.pose();
        assert!(((p.x_m - o.x_m).hypot(p.y_m - o.y_m) - 0.02).abs() < 1e-12, "2 cm off the tape: {p:?}");
        assert!((wrap(p.theta_rad - o.theta_rad).abs() - 0.05).abs() < 1e-12, "0.05 rad off the protractor");
        assert!(((plant.params().wheel_radius_m / 0.033 - 1.0).abs() - 0.02).abs() < 1e-12, "2 % wheels");
        assert_eq!(s.stack.world.duration_s, Some(60.0));
    }
    let seeds: Vec<_> = setups.iter().map(|s| s.stack.seed).collect();
    assert!(seeds[0] != seeds[1] && seeds[1] != seeds[2]);
    // Each sensor its own noise, the room one drift.
    let sensors: Vec<_> = setups.iter().map(|s| *s.stack.world.world.sensor().model()).collect();
    assert!(sensors[0].seed != sensors[1].seed && sensors[1].seed != sensors[2].seed);
    assert!(sensors.iter().all(|m| m.drift_seed == Some(room_drift_seed(1)) && m.ambient_drift == 2.0));
    assert_eq!(load_fleet("triangle-3").unwrap().robots.len(), 3);
    let e = load_fleet("no-such-fleet").unwrap_err().to_string();
    assert!(e.contains("line-3, triangle-3"), "{e}");
}

#[test]
fn separation_at_1_khz_agrees_with_the_ground_truth_and_catches_contacts() {
    // Two robots 0.5 m either side of the lamp (sensors 1 m apart), facing it: both seek it
    // and, with nothing yet keeping them apart, drive into each other.
    let preset = tb3(20.0);
    let setups: Vec<_> = [(1_u16, 0.6, PI), (2, -0.6, 0.0)]
        .into_iter()
        .map(|(id, x, th)| {
            let m = Pose::new(x, 0.0, th);
            robot_setup(&preset, &RobotSpec::exact(id, m, u64::from(id), 50 + u64::from(id)), &mission()).unwrap()
        })
        .collect();
    let mut fleet = Fleet::new(setups).unwrap();
    let mut subs: Vec<_> =
        fleet.robots().iter().map(|r| r.stack().bus().borrow_mut().ground_truth.subscribe()).collect();
    let mut rows: Vec<Vec<GroundTruth>> = vec![Vec::new(), Vec::new()];
    while let Some((i, _)) = fleet.step().unwrap() {
        let s = fleet.robots()[i].stack();
        let mut buf = [GroundTruth::zeroed(); 16];
        let n = s.bus().borrow_mut().ground_truth.drain_into(subs[i], s.now_ns(), &mut buf).kept;
        rows[i].extend_from_slice(&buf[..n]);
    }
    subs.clear();
    // The 100 Hz records of the two worlds, paired by world time.
    let mut min_100hz = f64::INFINITY;
    let mut paired = 0;
    for a in &rows[0] {
        if let Some(b) = rows[1].iter().find(|b| b.t_s == a.t_s) {
            min_100hz = min_100hz.min((a.x_m - b.x_m).hypot(a.y_m - b.y_m));
            paired += 1;
        }
    }
    assert!(paired > 1_900, "{paired} records paired of 2000");
    let sep = fleet.separation();
    let m = sep.min_sensor().unwrap();
    // Every 100 Hz instant is one of the 1 kHz ones; between two of them the sensors close
    // at most 2 x 0.22 m/s x 10 ms = 4.4 mm more.
    assert!(m.distance_m <= min_100hz + 1e-12, "1 kHz {m:?} vs 100 Hz {min_100hz}");
    assert!(m.distance_m >= min_100hz - 0.0045, "1 kHz {m:?} vs 100 Hz {min_100hz}");
    assert!(m.distance_m < 0.1, "both end at the lamp: {m:?}");
    assert!(sep.contacts() >= 1, "the bodies met");
    let c = sep.first_contact().unwrap();
    assert!(c.t_s > 0.5 && c.t_s < 20.0 && c.distance_m < 0.0, "{c:?}");
    assert!(sep.min_clearance().unwrap().distance_m < -0.05, "{:?}", sep.min_clearance());
    eprintln!(
        "min sensor separation {:.4} m at {:.3} s (100 Hz truth: {min_100hz:.4} m); first contact at {:.3} s; min clearance {:.3} m; {} contacts",
        m.distance_m,
        m.t_s,
        c.t_s,
        sep.min_clearance().unwrap().distance_m,
        sep.contacts()
    );
}

/// Per whole second: each robot's shared-frame position error (odometry through its frame
/// minus truth) and its drift bound.
struct DriftRun {
    /// `[second][robot] -> (error x, error y, bound)`.
    samples: Vec<Vec<(f64, f64, f64)>>,
}

fn drift_run(preset: &Preset, errors: &[OdometryError], bounds: (f64, f64)) -> DriftRun {
    let file = load_fleet("line-3").unwrap();
    let setups: Vec<_> = file
        .robots
        .iter()
        .zip(errors)
        .map(|(r, e)| {
            let m = r.axle_pose(0.10);
            let spec = RobotSpec { error: *e, ..RobotSpec::exact(r.id, m, 10 + u64::from(r.id), 20 + u64::from(r.id)) };
            robot_setup(preset, &spec, &mission()).unwrap()
        })
        .collect();
    let mut fleet = Fleet::new(setups).unwrap();
    let mut drift: Vec<_> = errors.iter().map(|_| DriftBound::new(bounds.0, bounds.1, 0.02)).collect();
    let start_ns = lightseek_harness::stack::START_NS;
    let mut next_sample_ns = start_ns;
    let mut samples = Vec::new();
    while let Some((i, p)) = fleet.step().unwrap() {
        if p == Proc::Daemon
            && let Some(o) = fleet.robots()[i].odometry_pose()
        {
            drift[i].update(&o);
        }
        if fleet.next_ns().is_none_or(|n| n > next_sample_ns) {
            let row = fleet
                .robots()
                .iter()
                .zip(&drift)
                .map(|(r, b)| {
                    let (est, truth) = (r.shared_pose().unwrap_or(r.frame().origin()), r.true_pose());
                    (est.x_m - truth.x_m, est.y_m - truth.y_m, b.position_m())
                })
                .collect();
            samples.push(row);
            next_sample_ns += 1_000_000_000;
        }
    }
    DriftRun { samples }
}

/// A lamp driven around a 1.5 m square at 0.075 m/s, so the robots keep moving for 60 s.
fn moving_lamp(mut preset: Preset) -> Preset {
    if let Field::InverseSquare(f) = &mut preset.world.field {
        let points = [[0.0, 0.0, 0.0], [20.0, 1.5, 0.0], [40.0, 1.5, 1.5], [60.0, 0.0, 1.5]];
        f.source = SourcePath::Waypoints { mode: WaypointMode::Linear, points: points.map(Waypoint::from).to_vec() };
    }
    preset
}

#[test]
fn shared_frames_drift_apart_with_2_percent_wheels_within_the_bound() {
    let wheels = |s: f64| OdometryError { wheel_radius_scale: 1.0 + s, ..OdometryError::NONE };
    let with_start = |s: f64, dx: f64, dh: f64| OdometryError {
        wheel_radius_scale: 1.0 + s,
        start_dx_m: dx,
        start_dy_m: 0.0,
        start_dheading_rad: dh,
    };
    // Robot 1: wheels 2 % large, robot 2: exact, robot 3: 2 % small.
    let wheels_only = [wheels(0.02), wheels(0.0), wheels(-0.02)];
    let and_start = [with_start(0.02, 0.02, 0.05), with_start(0.0, -0.02, 0.0), with_start(-0.02, 0.0, -0.05)];
    // (case, scenario, each robot's errors, the bounds its drift bound is given)
    type Case<'a> = (&'a str, Preset, &'a [OdometryError], (f64, f64));
    let cases: [Case<'_>; 4] = [
        ("fixed lamp, 2 % wheels", tb3(60.0), &wheels_only, (0.0, 0.0)),
        ("fixed lamp, + 0.05 rad, 2 cm", tb3(60.0), &and_start, (0.02, 0.05)),
        ("moving lamp, 2 % wheels", moving_lamp(tb3(60.0)), &wheels_only, (0.0, 0.0)),
        ("moving lamp, + 0.05 rad, 2 cm", moving_lamp(tb3(60.0)), &and_start, (0.02, 0.05)),
    ];
    eprintln!("| case | t (s) | robot 1 error / bound (m) | robot 2 | robot 3 | 1 vs 3 diverge (m) | 1 vs 2 (m) |");
    for (name, preset, errors, bounds) in cases {
        let run = drift_run(&preset, errors, bounds);
        assert!(run.samples.len() >= 60, "{name}: {} samples", run.samples.len());
        for (t, row) in run.samples.iter().enumerate() {
            for (k, (ex, ey, bound)) in row.iter().enumerate() {
                // The odometry is up to two ticks behind the world: 0.22 m/s x 20 ms.
                let e = ex.hypot(*ey);
                assert!(e <= bound + 0.0045, "{name}: robot {} at {t} s: error {e:.4} m, bound {bound:.4} m", k + 1);
            }
            if [10, 20, 30, 45, 60].contains(&t) {
                let d = |a: usize, b: usize| (row[a].0 - row[b].0).hypot(row[a].1 - row[b].1);
                let cell = |k: usize| format!("{:.3} / {:.3}", row[k].0.hypot(row[k].1), row[k].2);
                eprintln!(
                    "| {name} | {t} | {} | {} | {} | {:.3} | {:.3} |",
                    cell(0),
                    cell(1),
                    cell(2),
                    d(0, 2),
                    d(0, 1)
                );
            }
        }
        let last = run.samples.last().unwrap();
        let err = |k: usize| last[k].0.hypot(last[k].1);
        // The exact robot's odometry agrees with the truth to a few millimetres (ticks, lag).
        if bounds == (0.0, 0.0) {
            assert!(err(1) < 0.01, "{name}: exact wheels drifted {:.4} m", err(1));
        }
        assert!(err(0) > 0.01 && err(2) > 0.01, "{name}: 2 % wheels drift measurably ({:.4}, {:.4} m)", err(0), err(2));
    }
}

#[test]
fn a_process_killed_in_one_robot_leaves_the_others_as_alone() {
    let preset = tb3(8.0);
    let setups = far_apart(&preset);
    let alone: Vec<_> = setups.iter().map(|s| solo(s.stack.clone())).collect();
    let mut fleet = Fleet::new(setups).unwrap();
    let mut ts: Vec<_> = fleet.robots().iter().map(|r| Transcript::on(r.stack().bus())).collect();
    let start_ns = lightseek_harness::stack::START_NS;
    let (kill_ns, restart_ns) = (start_ns + 3_000_000_000, start_ns + 4_000_000_000);
    let mut killed = false;
    let mut restarted = false;
    while let Some((i, _)) = fleet.step().unwrap() {
        let s = fleet.robots()[i].stack();
        ts[i].drain(s.bus(), s.now_ns());
        let now = fleet.robots()[1].stack().now_ns();
        if !killed && now >= kill_ns {
            fleet.with_robot(1, |r| r.stack_mut().kill(Proc::Daemon)).unwrap();
            killed = true;
        }
        if killed && !restarted && now >= restart_ns {
            fleet.with_robot(1, |r| r.stack_mut().start(Proc::Daemon)).unwrap();
            restarted = true;
        }
    }
    assert!(restarted);
    assert!(ts[0].bytes == alone[0] && ts[2].bytes == alone[2], "robots 1 and 3 as alone");
    assert!(ts[1].bytes != alone[1]);
    // The restarted daemon ran its 4 s: about 400 ticks at 100 Hz.
    let ticks = fleet.robots()[1].stack().daemon().unwrap().node().ticks();
    assert!((395..=401).contains(&ticks), "{ticks} ticks after the restart");
}

#[test]
fn line_3_seeking_alone_the_first_arrival_is_the_best_of_three() {
    // No link yet: each robot seeks alone, so the fleet's first arrival within 0.10 m is the
    // best of three independent runs (the baseline item 5 compares against).
    eprintln!("| seed | robot 1 | robot 2 | robot 3 | first | final distances (m) |");
    for seed in 1..=3 {
        let mut file = load_fleet("line-3").unwrap();
        file.seed = seed;
        let mut fleet = Fleet::new(fleet_setups(&tb3(60.0), &file, &mission()).unwrap()).unwrap();
        while fleet.step().unwrap().is_some() {}
        let t = fleet.truth();
        let arrived: Vec<_> = t.arrived_s().to_vec();
        let cell = |a: Option<f64>| a.map_or("never".into(), |s| format!("{s:.2} s"));
        eprintln!(
            "| {seed} | {} | {} | {} | {} | {:.3}, {:.3}, {:.3} |",
            cell(arrived[0]),
            cell(arrived[1]),
            cell(arrived[2]),
            cell(t.first_arrival_s()),
            t.distance_m()[0],
            t.distance_m()[1],
            t.distance_m()[2]
        );
        let best = arrived.iter().flatten().copied().reduce(f64::min);
        assert_eq!(t.first_arrival_s(), best);
        // Measured (2026-12-24): each robot arrives at 22.7-24.8 s, the first at 22.7-23.6 s,
        // so the best of three gains under 2 s; all three end within 0.035 m of the lamp, on
        // top of each other: nothing keeps them apart yet.
        for (k, a) in arrived.iter().enumerate() {
            assert!(a.is_some_and(|s| (20.0..30.0).contains(&s)), "seed {seed} robot {}: {a:?}", k + 1);
        }
        let latest = arrived.iter().flatten().copied().reduce(f64::max).unwrap();
        assert!(latest - best.unwrap() < 2.0, "seed {seed}: {arrived:?}");
        assert!(t.distance_m().iter().all(|d| *d < 0.05), "seed {seed}: {:?}", t.distance_m());
        let sep = fleet.separation();
        assert!(sep.contacts() >= 1 && sep.min_sensor().unwrap().distance_m < 0.05, "seed {seed}: they meet");
        eprintln!("    min sensor separation {:?}, contacts {}", sep.min_sensor(), sep.contacts());
    }
}

#[test]
fn a_miscalibrated_sensor_reads_gain_times_the_light_plus_offset_and_still_finds_the_lamp() {
    // Two robots from the same start and seeds: one with a sensor reading 10 % high and
    // 20 lx over, one exact. The world's truth records the light as each sensor sees it.
    let preset = tb3(30.0);
    let exact = RobotSpec::exact(1, Pose::new(2.1, 0.0, PI), 3, 4);
    let off = RobotSpec { calibration: SensorCalibration { gain: 1.1, offset_lx: 20.0 }, ..exact };
    let setups: Vec<_> = [exact, off].iter().map(|s| robot_setup(&preset, s, &mission()).unwrap()).collect();
    let seen0: Vec<_> = setups.iter().map(|s| s.stack.world.world.ground_truth().true_light).collect();
    assert!((seen0[0] - (237.5 / (4.0 + 0.25) + 50.0)).abs() < 1e-9, "{seen0:?}");
    assert!((seen0[1] - (1.1 * seen0[0] + 20.0)).abs() < 1e-9, "{seen0:?}");
    let mut fleet = Fleet::new(setups).unwrap();
    while fleet.step().unwrap().is_some() {}
    let arrived = fleet.truth().arrived_s();
    // Both arrive as the tb3 preset does from 2 m (13.6 s and 13.4 s measured): the log
    // objective turns the gain into a constant the gradient does not see, and 20 lx on a
    // 50 lx ambient hardly flattens it.
    let (a, b) = (arrived[0].unwrap(), arrived[1].unwrap());
    assert!((12.0..16.0).contains(&a) && (a - b).abs() < 1.0, "{arrived:?}");
    eprintln!("arrivals: exact {:?}, 1.1x + 20 lx {:?}", arrived[0], arrived[1]);
}

#[test]
fn the_fleet_file_draws_sensor_calibrations() {
    let mut file = load_fleet("line-3").unwrap();
    file.sim_error.sensor_gain = 0.05;
    file.sim_error.sensor_offset_lx = 10.0;
    let setups = fleet_setups(&tb3(1.0), &file, &mission()).unwrap();
    for s in &setups {
        assert!(((s.calibration.gain - 1.0).abs() - 0.05).abs() < 1e-15 && s.calibration.offset_lx.abs() == 10.0);
        let Field::InverseSquare(f) = s.stack.world.world.field() else { panic!("the tb3 lamp") };
        assert!((f.power - 237.5 * s.calibration.gain).abs() < 1e-9);
        assert!((f.ambient - (50.0 * s.calibration.gain + s.calibration.offset_lx)).abs() < 1e-9);
    }
    // The odometry errors are drawn from their own stream: the same with or without.
    let plain = fleet_setups(&tb3(1.0), &load_fleet("line-3").unwrap(), &mission()).unwrap();
    assert!(setups.iter().zip(&plain).all(|(a, b)| a.error == b.error && b.calibration == SensorCalibration::NONE));
}

#[test]
fn an_empty_fleet_has_nothing_to_run() {
    let mut fleet = Fleet::new(Vec::new()).unwrap();
    assert!(fleet.step().unwrap().is_none());
    assert_eq!(fleet.separation().instants(), 0);
    assert_eq!(fleet.truth().first_arrival_s(), None);
}
