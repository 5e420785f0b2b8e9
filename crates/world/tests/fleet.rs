//! The fleet's parts on exact numbers: the fleet file's rules name their keys, odometry maps
//! into the shared frame and back, drawn errors have the magnitudes asked for, the drift
//! bound holds on a straight run and a turn, separation and contacts on known poses.

use std::f64::consts::{FRAC_PI_2, PI};

use lightseek_config::ConfigError;
use lightseek_world::fleet::{
    BODY_RADIUS_M, DriftBound, FleetConfig, OdometryError, Separation, SharedFrame, body_centre,
};
use lightseek_world::{Pose, PoseReference, Tb3PlantParams};
use nalgebra::Vector2;

const LINE: &str = r#"
name = "line"
preset = "tb3"
seed = 3
[[robots]]
id = 1
x_m = 3.0
y_m = -0.5
heading_deg = 180.0
[[robots]]
id = 2
x_m = 3.0
y_m = 0.0
heading_deg = 180.0
[[robots]]
id = 7
x_m = 3.0
y_m = 0.5
heading_deg = 180.0
reference = "sensor"
[sim_error]
wheel_radius = 0.02
start_heading_rad = 0.05
"#;

fn with(text: &str, from: &str, to: &str) -> Result<FleetConfig, ConfigError> {
    assert!(text.contains(from), "{from}");
    FleetConfig::from_toml_str(&text.replacen(from, to, 1))
}

fn field_of(e: ConfigError) -> String {
    e.to_string()
}

#[test]
fn a_fleet_file_parses_with_its_defaults() {
    let f = FleetConfig::from_toml_str(LINE).unwrap();
    assert_eq!(f.robots.len(), 3);
    assert_eq!(f.seed, 3);
    assert_eq!(f.duration_s, None);
    assert_eq!(f.robots[0].reference, PoseReference::Axle);
    assert_eq!(f.sim_error.wheel_radius, 0.02);
    assert_eq!(f.sim_error.start_position_m, 0.0);
    // The sensor-referenced robot's axle is 0.10 m behind its sensor, facing -x.
    let p = f.robots[2].axle_pose(0.10);
    assert!((p.x_m - 3.10).abs() < 1e-12 && (p.y_m - 0.5).abs() < 1e-12, "{p:?}");
    assert!((p.theta_rad - PI).abs() < 1e-12);
}

#[test]
fn every_rule_names_its_key() {
    let cases = [
        (
            "heading_deg = 180.0\n[[robots]]\nid = 2",
            "heading_deg = 400.0\n[[robots]]\nid = 2",
            "`robots[0].heading_deg`",
        ),
        ("id = 7", "id = 2", "`robots[2].id` = 2: is already the id of `robots[1]`"),
        ("id = 7", "id = 0", "`robots[2].id` = 0: must be 1-65535"),
        ("y_m = 0.0", "y_m = nan", "`robots[1].y_m` = NaN: must be finite"),
        ("y_m = 0.0", "y_m = -0.3", "`robots[1]` overlaps `robots[0]`"),
        ("wheel_radius = 0.02", "wheel_radius = 0.3", "`sim_error.wheel_radius` = 0.3: must be in [0, 0.2]"),
        ("start_heading_rad = 0.05", "start_heading_rad = -0.05", "`sim_error.start_heading_rad`"),
        ("seed = 3", "seed = 3\nduration_s = 0.0", "`duration_s` = 0: must be positive"),
        ("seed = 3", "seed = 3\nspeed = 1", "unknown field `speed`"),
        (
            "wheel_radius = 0.02",
            "wheel_radius = 0.02\nsensor_gain = 0.6",
            "`sim_error.sensor_gain` = 0.6: must be in [0, 0.5]",
        ),
        ("wheel_radius = 0.02", "wheel_radius = 0.02\nsensor_offset_lx = -1", "`sim_error.sensor_offset_lx`"),
    ];
    for (from, to, want) in cases {
        let got = field_of(with(LINE, from, to).unwrap_err());
        assert!(got.contains(want), "{to}: {got}");
    }
    let none = LINE.split("[[robots]]").next().unwrap().to_owned() + "robots = []\n";
    assert!(field_of(FleetConfig::from_toml_str(&none).unwrap_err()).contains("`robots` = []: must have at least one"));
}

#[test]
fn odometry_maps_into_the_shared_frame_and_back() {
    // Started at (3, -0.5) facing -x: 1 m forward and 0.2 m to the left in odometry is
    // (2, -0.7) in the shared frame, heading -x + 90 degrees = -y.
    let frame = SharedFrame::new(Pose::new(3.0, -0.5, PI));
    let shared = frame.to_shared(&Pose::new(1.0, 0.2, FRAC_PI_2));
    assert!((shared.x_m - 2.0).abs() < 1e-12 && (shared.y_m + 0.7).abs() < 1e-12, "{shared:?}");
    assert!((shared.theta_rad + FRAC_PI_2).abs() < 1e-12, "{shared:?}");
    let back = frame.to_odom(&shared);
    assert!((back.x_m - 1.0).abs() < 1e-12 && (back.y_m - 0.2).abs() < 1e-12);
    assert!((back.theta_rad - FRAC_PI_2).abs() < 1e-12);
}

#[test]
fn drawn_errors_have_the_magnitudes_asked_for_and_differ_per_robot() {
    let e: Vec<_> = (1..=20).map(|id| OdometryError::draw(0.02, 0.05, 0.03, 9, id)).collect();
    for x in &e {
        assert!(((x.wheel_radius_scale - 1.0).abs() - 0.02).abs() < 1e-15, "{x:?}");
        assert!((x.start_dheading_rad.abs() - 0.05).abs() < 1e-15);
        assert!((x.start_position_error_m() - 0.03).abs() < 1e-12);
    }
    let larger = e.iter().filter(|x| x.wheel_radius_scale > 1.0).count();
    assert!((5..=15).contains(&larger), "{larger} of 20 larger: signs are drawn");
    assert_eq!(e[4], OdometryError::draw(0.02, 0.05, 0.03, 9, 5), "a robot's errors depend on seed and id only");
    assert_ne!(e[4], OdometryError::draw(0.02, 0.05, 0.03, 10, 5));
    let p = e[0].true_params(&Tb3PlantParams::default());
    assert!((p.wheel_radius_m - 0.033 * e[0].wheel_radius_scale).abs() < 1e-15);
    assert_eq!(p.wheel_separation_m, 0.160);
    let start = OdometryError { start_dx_m: 0.01, start_dy_m: -0.02, start_dheading_rad: 0.05, ..OdometryError::NONE }
        .true_start(&Pose::new(1.0, 2.0, 0.5));
    assert_eq!((start.x_m, start.y_m, start.theta_rad), (1.01, 1.98, 0.55));
}

#[test]
fn the_drift_bound_is_exact_on_a_straight_run_and_holds_on_a_turn() {
    // Wheels 2 % large: a true 1 m reads 1/1.02 m; the error, 0.0196 m, is the bound.
    let mut b = DriftBound::new(0.0, 0.0, 0.02);
    let odo_m = 1.0 / 1.02;
    for i in 0..=100 {
        b.update(&Pose::new(odo_m * f64::from(i) / 100.0, 0.0, 0.0));
    }
    assert!((b.position_m() - 0.02 * odo_m).abs() < 1e-12, "{}", b.position_m());
    assert!((b.position_m() - (1.0 - odo_m)).abs() < 1e-12);
    assert_eq!(b.heading_rad(), 0.0);
    // A quarter circle of radius 1 m in odometry (turning left); the truth turns 2 % more
    // and goes 2 % further. The bound covers the true error.
    let mut b = DriftBound::new(0.0, 0.05, 0.02);
    let (mut true_x, mut true_y) = (0.0_f64, 0.0_f64);
    let s = 1.02;
    let n = 1000;
    let (mut ox, mut oy) = (0.0, 0.0);
    for i in 0..=n {
        let th = FRAC_PI_2 * f64::from(i) / f64::from(n);
        (ox, oy) = (th.sin(), 1.0 - th.cos());
        b.update(&Pose::new(ox, oy, th));
        if i > 0 {
            // Truth: true heading = start error + s * odometry heading; speed s times.
            let mid = 0.05 + s * FRAC_PI_2 * (f64::from(i) - 0.5) / f64::from(n);
            let ds = s * FRAC_PI_2 / f64::from(n);
            true_x += ds * mid.cos();
            true_y += ds * mid.sin();
        }
    }
    // The shared frame's estimate is the odometry itself (measured start at the origin).
    let err = (true_x - ox).hypot(true_y - oy);
    assert!(err > 0.05 && err < b.position_m(), "error {err}, bound {}", b.position_m());
    assert!((b.heading_rad() - (0.05 + 0.02 * FRAC_PI_2)).abs() < 1e-9);
    assert!((b.path_m() - FRAC_PI_2).abs() < 1e-5);
}

fn robot(x_m: f64, y_m: f64, theta_rad: f64) -> (Pose, [f64; 2]) {
    let p = Pose::new(x_m, y_m, theta_rad);
    (p, [x_m + 0.1 * theta_rad.cos(), y_m + 0.1 * theta_rad.sin()])
}

#[test]
fn separation_and_contacts_on_known_poses() {
    let mut s = Separation::new();
    // Two robots face each other, axles 0.60 m apart: sensors 0.40 m apart, bodies'
    // centres 0.60 + 2 * 0.032 m apart.
    s.record(0.0, &[robot(0.0, 0.0, 0.0), robot(0.6, 0.0, PI), robot(0.0, 2.0, 0.0)]);
    let m = s.min_sensor().unwrap();
    assert_eq!((m.a, m.b), (0, 1));
    assert!((m.distance_m - 0.40).abs() < 1e-12, "{m:?}");
    let c = s.min_clearance().unwrap();
    assert!((c.distance_m - (0.664 - 2.0 * BODY_RADIUS_M)).abs() < 1e-12, "{c:?}");
    assert_eq!(s.contacts(), 0);
    // Axles 0.15 m apart: centres 0.214 m, still clear by 0.004 m; at 0.14 m they touch.
    s.record(1.0, &[robot(0.0, 0.0, 0.0), robot(0.15, 0.0, PI), robot(0.0, 2.0, 0.0)]);
    s.record(1.001, &[robot(0.0, 0.0, 0.0), robot(0.14, 0.0, PI), robot(0.0, 2.0, 0.0)]);
    assert_eq!(s.contacts(), 1, "one touching spell is one contact");
    let first = s.first_contact().unwrap();
    assert_eq!((first.t_s, first.a, first.b), (1.001, 0, 1));
    assert!((first.distance_m + 0.006).abs() < 1e-12, "{first:?}");
    // Apart again, then touching again: a second contact.
    s.record(2.0, &[robot(0.0, 0.0, 0.0), robot(1.0, 0.0, PI), robot(0.0, 2.0, 0.0)]);
    s.record(3.0, &[robot(0.0, 0.0, 0.0), robot(0.14, 0.0, PI), robot(0.0, 2.0, 0.0)]);
    assert_eq!(s.contacts(), 2);
    // The sensors (0.10 m ahead of each axle) passed each other: closest at axles 0.15 m apart.
    let m = s.min_sensor().unwrap();
    assert!((m.distance_m - 0.05).abs() < 1e-12 && m.t_s == 1.0, "{m:?}");
    assert_eq!(s.instants(), 5);
    let centre = body_centre(&Pose::new(1.0, 1.0, FRAC_PI_2));
    assert!((centre.x - 1.0).abs() < 1e-12 && (centre.y - 0.968).abs() < 1e-12);
}

#[test]
fn a_miscalibrated_sensor_sees_gain_times_the_field_plus_offset() {
    use lightseek_world::fleet::SensorCalibration;
    use lightseek_world::{InverseSquareField, QuadraticField, SourcePath};
    // The tb3 preset's lamp: 1000 lx under it (237.5 / 0.25 + 50), 50 lx ambient.
    let lamp = lightseek_world::Field::InverseSquare(InverseSquareField {
        power: 237.5,
        height_m: 0.5,
        ambient: 50.0,
        source: SourcePath::fixed(0.0, 0.0),
    });
    let c = SensorCalibration { gain: 1.05, offset_lx: 10.0 };
    let seen = c.seen_field(&lamp);
    for p in [Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.5)] {
        let (truth, read) = (lamp.value(3.0, p), seen.value(3.0, p));
        assert!((read - (1.05 * truth + 10.0)).abs() < 1e-9, "{truth} -> {read}");
    }
    assert!((seen.value(0.0, Vector2::zeros()) - 1060.0).abs() < 1e-9);
    assert_eq!(seen.source(0.0), lamp.source(0.0));
    let q = lightseek_world::Field::Quadratic(QuadraticField::seed_phase1());
    let p = Vector2::new(2.0, 2.0);
    let read = c.seen_field(&q).value(0.0, p);
    assert!((read - (1.05 * q.value(0.0, p) + 10.0)).abs() < 1e-12, "{read}");
    let drawn: Vec<_> = (1..=20).map(|id| SensorCalibration::draw(0.05, 10.0, 4, id)).collect();
    assert!(drawn.iter().all(|d| ((d.gain - 1.0).abs() - 0.05).abs() < 1e-15 && d.offset_lx.abs() == 10.0));
    assert!(drawn.iter().any(|d| d.offset_lx > 0.0) && drawn.iter().any(|d| d.offset_lx < 0.0));
    assert_ne!(drawn[0], SensorCalibration::draw(0.05, 10.0, 5, 1));
}

#[test]
fn sensors_with_one_drift_seed_share_the_rooms_drift_and_keep_their_own_noise() {
    use lightseek_world::{LightSensor, LightSensorModel};
    let room = |seed: u64, drift_seed: Option<u64>, noise_abs: f64| LightSensorModel {
        ambient_drift: 2.0,
        ambient_drift_tau_s: 5.0,
        noise_abs,
        seed,
        drift_seed,
        ..LightSensorModel::ideal(0.02)
    };
    let readings = |model: LightSensorModel| {
        let mut s = LightSensor::new(model).unwrap();
        (0..3000).filter_map(|k| s.poll(f64::from(k) * 0.001, || 100.0).map(|r| r.value)).collect::<Vec<_>>()
    };
    // No noise: the readings are the true 100 lx plus the drift alone.
    let a = readings(room(1, Some(42), 0.0));
    assert_eq!(a.len(), 150);
    assert_eq!(a, readings(room(2, Some(42), 0.0)), "one drift seed, one drift, whatever the noise seed");
    assert_ne!(a, readings(room(1, Some(43), 0.0)));
    assert_eq!(readings(room(1, None, 0.0)), readings(room(1, Some(1), 0.0)), "none: the sensor's own seed");
    assert!(a.iter().any(|v| (v - 100.0).abs() > 0.5), "the drift moves: {:?}", &a[140..]);
    // With noise the two differ by their noise only.
    let (n1, n2) = (readings(room(1, Some(42), 1.0)), readings(room(2, Some(42), 1.0)));
    assert_ne!(n1, n2);
    let mean_diff = n1.iter().zip(&n2).map(|(x, y)| x - y).sum::<f64>() / n1.len() as f64;
    assert!(mean_diff.abs() < 0.4, "common drift cancels: mean difference {mean_diff}");
}
