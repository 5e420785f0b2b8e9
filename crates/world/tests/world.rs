//! The whole world: stepping, ground truth, command checks, config validation and TOML.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_world::{
    Field, InvalidValue, LightSensorModel, Plant, PlantCommand, PlantConfig, PoseReference, QuadraticField, SourcePath,
    StepError, Tb3PlantParams, Waypoint, WaypointMode, World, WorldConfig,
};
use nalgebra::Vector2;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn seed_world() -> WorldConfig {
    WorldConfig {
        dt_s: 0.001,
        field: Field::from(QuadraticField::seed_phase1()),
        plant: PlantConfig::Holonomic { x_m: 2.0, y_m: 2.0 },
        sensor: LightSensorModel::ideal(0.01),
    }
}

fn tb3_world() -> WorldConfig {
    WorldConfig {
        plant: PlantConfig::Tb3 {
            x_m: 0.0,
            y_m: 1.0,
            theta_rad: 0.0,
            reference: PoseReference::Axle,
            params: Tb3PlantParams { lag_tau_s: 0.0, ..Tb3PlantParams::default() },
        },
        ..seed_world()
    }
}

#[test]
fn holonomic_world_reaches_the_source() {
    let mut w = World::new(&seed_world()).unwrap();
    let g0 = w.ground_truth();
    assert_eq!(g0.t_s, 0.0);
    assert_eq!(g0.true_light, 8.0);
    assert_eq!(g0.sensor_point, Vector2::new(2.0, 2.0));
    assert_eq!(g0.source, Vector2::new(1.0, 1.0));

    let mut readings = Vec::new();
    for _ in 0..1000 {
        let cmd = PlantCommand::Velocity { ux_mps: -1.0, uy_mps: -1.0 };
        if let Some(r) = w.step(cmd).unwrap() {
            readings.push(r);
        }
    }
    let g = w.ground_truth();
    assert!(close(g.t_s, 1.0, 1e-12));
    assert!(close(g.pose.x_m, 1.0, 1e-12) && close(g.pose.y_m, 1.0, 1e-12), "{g:?}");
    assert!(close(g.true_light, 10.0, 1e-12));
    // 100 Hz over [0, 1): samples at 0.00 .. 0.99, each seeing the state at its time.
    assert_eq!(readings.len(), 100);
    assert_eq!(readings[0].value, 8.0);
    let r = readings[50];
    assert!(close(r.t_measured_s, 0.5, 1e-9));
    // At t = 0.5 the point is at (1.5, 1.5): 10 - 0.125 - 0.375.
    assert!(close(r.value, 9.5, 1e-9), "{r:?}");
}

#[test]
fn tb3_world_drives_and_senses_ahead_of_the_axle() {
    let mut w = World::new(&tb3_world()).unwrap();
    let g0 = w.ground_truth();
    assert!(close(g0.sensor_point.x, 0.1, 1e-15) && close(g0.sensor_point.y, 1.0, 1e-15));
    // The sensor sits at (0.1, 1): 10 - 0.81 / 2.
    assert!(close(g0.true_light, 9.595, 1e-12));

    let cmd = PlantCommand::Wheels { left_radps: 5.0, right_radps: 5.0 };
    let mut last = None;
    for _ in 0..2000 {
        if let Some(r) = w.step(cmd).unwrap() {
            last = Some(r);
        }
    }
    let g = w.ground_truth();
    assert!(close(g.pose.x_m, 0.33, 1e-12), "{g:?}");
    assert!(close(g.sensor_point.x, 0.43, 1e-12));
    let expected = 10.0 - 0.5 * (0.43_f64 - 1.0).powi(2);
    assert!(close(g.true_light, expected, 1e-12));
    // Last sample at 1.99 s: the axle was at 0.165 * 1.99 m.
    let r = last.unwrap();
    assert!(close(r.t_measured_s, 1.99, 1e-9));
    let sx = 0.165 * 1.99 + 0.1;
    assert!(close(r.value, 10.0 - 0.5 * (sx - 1.0) * (sx - 1.0), 1e-9));
    assert!(matches!(w.plant(), Plant::Tb3(p) if p.encoder_ticks().0 == 6519));
}

#[test]
fn mismatched_commands_are_refused_without_side_effects() {
    let mut w = World::new(&tb3_world()).unwrap();
    let e = w.step(PlantCommand::Velocity { ux_mps: 0.1, uy_mps: 0.0 });
    assert_eq!(e, Err(StepError::CommandMismatch { plant: "tb3", command: "velocity" }));
    assert_eq!(w.steps(), 0);
    assert_eq!(w.sensor().pending(), 0);
    // The refused step did not consume the t = 0 sample.
    let r = w.step(PlantCommand::Wheels { left_radps: 0.0, right_radps: 0.0 }).unwrap();
    assert!(r.is_some());

    let mut h = World::new(&seed_world()).unwrap();
    let e = h.advance(PlantCommand::Wheels { left_radps: 1.0, right_radps: 1.0 }).unwrap_err();
    assert_eq!(e.to_string(), "a wheels command cannot drive a holonomic plant");
}

#[test]
fn long_runs_keep_an_exact_clock() {
    let mut w = World::new(&seed_world()).unwrap();
    let mut n = 0u32;
    for _ in 0..200_000 {
        if w.step(PlantCommand::Velocity { ux_mps: 0.0, uy_mps: 0.0 }).unwrap().is_some() {
            n += 1;
        }
    }
    assert_eq!(w.time_s(), 200.0);
    assert_eq!(n, 20_000);
}

#[test]
fn ground_truth_tracks_a_moving_source() {
    let mut cfg = seed_world();
    cfg.field = Field::from(QuadraticField {
        source: SourcePath::Waypoints {
            mode: WaypointMode::Jump,
            points: vec![Waypoint { t_s: 0.0, x_m: 1.0, y_m: 1.0 }, Waypoint { t_s: 0.5, x_m: 3.0, y_m: 1.0 }],
        },
        ..QuadraticField::seed_phase1()
    });
    let mut w = World::new(&cfg).unwrap();
    for _ in 0..499 {
        w.step(PlantCommand::Velocity { ux_mps: 0.0, uy_mps: 0.0 }).unwrap();
    }
    assert_eq!(w.ground_truth().source, Vector2::new(1.0, 1.0));
    w.step(PlantCommand::Velocity { ux_mps: 0.0, uy_mps: 0.0 }).unwrap();
    let g = w.ground_truth();
    assert_eq!(g.source, Vector2::new(3.0, 1.0));
    // Robot at (2, 2): 10 - 1/2 - 3/2 either way, by symmetry in x.
    assert_eq!(g.true_light, 8.0);
}

#[test]
fn config_errors_carry_the_full_key() {
    let mut c = seed_world();
    c.dt_s = 0.0;
    assert_eq!(World::new(&c).unwrap_err().key(), "dt_s");

    let mut c = seed_world();
    c.field = Field::from(QuadraticField { ky: -3.0, ..QuadraticField::seed_phase1() });
    assert_eq!(c.validate(), Err(InvalidValue::new("field.ky", -3.0, "must be positive")));

    let mut c = tb3_world();
    if let PlantConfig::Tb3 { params, .. } = &mut c.plant {
        params.wheel_separation_m = 0.0;
    }
    assert_eq!(c.validate().unwrap_err().key(), "plant.params.wheel_separation_m");

    let mut c = seed_world();
    c.sensor.noise_abs = f64::NAN;
    assert_eq!(c.validate().unwrap_err().key(), "sensor.noise_abs");

    let mut c = seed_world();
    c.sensor.period_s = 0.0005;
    let e = c.validate().unwrap_err();
    assert!(e.rule.starts_with("must be at least"), "{e}");
    assert_eq!(e.key(), "sensor.period_s");
}

#[test]
fn world_config_parses_from_toml() {
    let text = r#"
[field]
kind = "inverse-square"
power = 237.5
height_m = 0.5
ambient = 50.0
source = { kind = "fixed", x_m = 1.0, y_m = 1.0 }

[plant]
kind = "tb3"
x_m = 0.0
y_m = 0.0
theta_rad = 0.5

[plant.params]
lag_tau_s = 0.02

[sensor]
period_s = 0.02
noise_rel = 0.01
seed = 42
"#;
    let c: WorldConfig = toml::from_str(text).unwrap();
    assert_eq!(c.dt_s, 0.001);
    assert!(c.validate().is_ok());
    let PlantConfig::Tb3 { theta_rad, params, .. } = c.plant else {
        panic!("expected a tb3 plant, got {:?}", c.plant);
    };
    assert_eq!(theta_rad, 0.5);
    assert_eq!(params.lag_tau_s, 0.02);
    assert_eq!(params.wheel_radius_m, 0.033);
    assert_eq!(c.sensor.seed, 42);

    let minimal = r#"
field = { kind = "quadratic", peak = 10.0, kx = 1.0, ky = 3.0, source = { kind = "fixed", x_m = 1.0, y_m = 1.0 } }
plant = { kind = "holonomic", x_m = 2.0, y_m = 2.0 }
"#;
    let c: WorldConfig = toml::from_str(minimal).unwrap();
    assert_eq!(c.sensor, LightSensorModel::default());
    assert!(World::new(&c).is_ok());

    let typo = minimal.replace("y_m = 2.0", "y_m = 2.0, z_m = 0.0");
    let e = toml::from_str::<WorldConfig>(&typo).unwrap_err();
    assert!(e.to_string().contains("z_m"), "{e}");
    let e = toml::from_str::<WorldConfig>(&format!("{minimal}\ndt = 0.001")).unwrap_err();
    assert!(e.to_string().contains("dt"), "{e}");
}

#[test]
fn noisy_worlds_with_the_same_seed_agree() {
    let mut c = tb3_world();
    c.sensor = LightSensorModel { noise_rel: 0.02, seed: 1234, ..LightSensorModel::ideal(0.02) };
    let run = |c: &WorldConfig| -> Vec<f64> {
        let mut w = World::new(c).unwrap();
        let cmd = PlantCommand::Wheels { left_radps: 3.0, right_radps: 4.0 };
        (0..5000).filter_map(|_| w.step(cmd).unwrap()).map(|r| r.value).collect()
    };
    let a = run(&c);
    assert_eq!(a.len(), 250);
    assert_eq!(a, run(&c));
}

#[test]
fn a_sensor_referenced_start_puts_the_sensor_there_for_any_heading() {
    for theta in [0.0, 1.0, -2.5, std::f64::consts::PI] {
        let mut c = tb3_world();
        c.plant = PlantConfig::Tb3 {
            x_m: 2.0,
            y_m: -0.5,
            theta_rad: 0.0,
            reference: PoseReference::Sensor,
            params: Tb3PlantParams::default(),
        };
        c.plant.set_heading_rad(theta);
        let w = World::new(&c).unwrap();
        let p = w.ground_truth().sensor_point;
        assert!((p.x - 2.0).abs() < 1e-12 && (p.y + 0.5).abs() < 1e-12, "{theta}: {p:?}");
        let axle = c.plant.tb3_axle_start().unwrap();
        assert!((axle.theta_rad - theta).abs() < 1e-15);
        let back = lightseek_world::sensor_point_of(&axle, 0.10);
        assert!((back - p).norm() < 1e-12);
    }
}
