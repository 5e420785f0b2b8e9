//! Light fields: values, analytic gradients against finite differences, moving sources, validation.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_world::{Field, InvalidValue, InverseSquareField, QuadraticField, SourcePath, Waypoint, WaypointMode};
use nalgebra::Vector2;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn path(mode: WaypointMode) -> SourcePath {
    SourcePath::Waypoints {
        mode,
        points: vec![
            Waypoint { t_s: 10.0, x_m: 0.0, y_m: 0.0 },
            Waypoint { t_s: 20.0, x_m: 2.0, y_m: 0.0 },
            Waypoint { t_s: 30.0, x_m: 2.0, y_m: 2.0 },
        ],
    }
}

#[test]
fn quadratic_seed_field_values_and_gradients() {
    let f = Field::from(QuadraticField::seed_phase1());
    assert_eq!(f.value(0.0, Vector2::new(1.0, 1.0)), 10.0);
    // The seed's start point: 10 - 1/2 - 3/2.
    assert_eq!(f.value(0.0, Vector2::new(2.0, 2.0)), 8.0);
    assert_eq!(f.gradient(0.0, Vector2::new(2.0, 2.0)), Vector2::new(-1.0, -3.0));
    // 10 - 1/2 * 1 - 3/2 * 0.25
    assert_eq!(f.value(5.0, Vector2::new(0.0, 1.5)), 9.125);
    assert_eq!(f.gradient(5.0, Vector2::new(0.0, 1.5)), Vector2::new(1.0, -1.5));
    assert_eq!(f.gradient(0.0, Vector2::new(1.0, 1.0)), Vector2::zeros());
    assert_eq!(f.source(123.0), Vector2::new(1.0, 1.0));
}

#[test]
fn inverse_square_from_peak() {
    let f = InverseSquareField::from_peak(1000.0, 0.05, 0.5, SourcePath::fixed(1.0, -1.0)).unwrap();
    assert!(close(f.ambient, 50.0, 1e-12));
    assert!(close(f.power, 237.5, 1e-12));
    assert!(close(f.peak_lx(), 1000.0, 1e-9));
    let field = Field::from(f);
    assert!(close(field.value(0.0, Vector2::new(1.0, -1.0)), 1000.0, 1e-9));
    // 0.5 m off the source: 237.5 / (0.25 + 0.25) + 50.
    assert!(close(field.value(0.0, Vector2::new(1.5, -1.0)), 525.0, 1e-9));
    // Far away the field tends to the ambient level.
    assert!(close(field.value(0.0, Vector2::new(1000.0, 0.0)), 50.0, 1e-3));
    assert_eq!(field.gradient(0.0, Vector2::new(1.0, -1.0)), Vector2::zeros());
}

#[test]
fn inverse_square_gradient_matches_finite_differences() {
    let field = Field::from(InverseSquareField::from_peak(1000.0, 0.05, 0.5, SourcePath::fixed(0.3, 0.7)).unwrap());
    let h = 1e-6;
    for &(x, y) in &[(0.0, 0.0), (0.31, 0.69), (1.5, -2.0), (-0.2, 0.9), (3.0, 3.0)] {
        let p = Vector2::new(x, y);
        let g = field.gradient(0.0, p);
        let dx = (field.value(0.0, p + Vector2::new(h, 0.0)) - field.value(0.0, p - Vector2::new(h, 0.0))) / (2.0 * h);
        let dy = (field.value(0.0, p + Vector2::new(0.0, h)) - field.value(0.0, p - Vector2::new(0.0, h))) / (2.0 * h);
        let scale = g.norm().max(1.0);
        assert!(close(g.x, dx, 1e-6 * scale), "x at {p:?}: {} vs {dx}", g.x);
        assert!(close(g.y, dy, 1e-6 * scale), "y at {p:?}: {} vs {dy}", g.y);
    }
}

#[test]
fn quadratic_gradient_matches_finite_differences() {
    let field = Field::from(QuadraticField { peak: 3.0, kx: 0.7, ky: 2.5, source: path(WaypointMode::Linear) });
    let h = 1e-5;
    for &t_s in &[0.0, 14.0, 27.5, 99.0] {
        let p = Vector2::new(0.4, -1.3);
        let g = field.gradient(t_s, p);
        let dx = (field.value(t_s, p + Vector2::new(h, 0.0)) - field.value(t_s, p - Vector2::new(h, 0.0))) / (2.0 * h);
        let dy = (field.value(t_s, p + Vector2::new(0.0, h)) - field.value(t_s, p - Vector2::new(0.0, h))) / (2.0 * h);
        assert!(close(g.x, dx, 1e-8) && close(g.y, dy, 1e-8), "t {t_s}");
    }
}

#[test]
fn jump_path_holds_each_waypoint_until_the_next() {
    let p = path(WaypointMode::Jump);
    assert_eq!(p.position(-5.0), Vector2::new(0.0, 0.0));
    assert_eq!(p.position(10.0), Vector2::new(0.0, 0.0));
    assert_eq!(p.position(19.999), Vector2::new(0.0, 0.0));
    assert_eq!(p.position(20.0), Vector2::new(2.0, 0.0));
    assert_eq!(p.position(29.0), Vector2::new(2.0, 0.0));
    assert_eq!(p.position(30.0), Vector2::new(2.0, 2.0));
    assert_eq!(p.position(1e6), Vector2::new(2.0, 2.0));
}

#[test]
fn linear_path_interpolates_between_waypoints() {
    let p = path(WaypointMode::Linear);
    assert_eq!(p.position(0.0), Vector2::new(0.0, 0.0));
    assert_eq!(p.position(10.0), Vector2::new(0.0, 0.0));
    assert_eq!(p.position(15.0), Vector2::new(1.0, 0.0));
    assert_eq!(p.position(17.5), Vector2::new(1.5, 0.0));
    assert_eq!(p.position(20.0), Vector2::new(2.0, 0.0));
    assert_eq!(p.position(25.0), Vector2::new(2.0, 1.0));
    assert_eq!(p.position(30.0), Vector2::new(2.0, 2.0));
    assert_eq!(p.position(45.0), Vector2::new(2.0, 2.0));
}

#[test]
fn single_waypoint_path_is_fixed() {
    for mode in [WaypointMode::Jump, WaypointMode::Linear] {
        let p = SourcePath::Waypoints { mode, points: vec![Waypoint { t_s: 5.0, x_m: 1.0, y_m: 2.0 }] };
        assert!(p.validate().is_ok());
        for t in [0.0, 5.0, 50.0] {
            assert_eq!(p.position(t), Vector2::new(1.0, 2.0));
        }
    }
}

#[test]
fn field_peak_follows_a_moving_source() {
    let field = Field::from(QuadraticField { peak: 10.0, kx: 1.0, ky: 3.0, source: path(WaypointMode::Linear) });
    for t in [0.0, 12.0, 20.0, 26.0, 40.0] {
        let s = field.source(t);
        assert_eq!(field.value(t, s), 10.0);
        assert_eq!(field.gradient(t, s), Vector2::zeros());
    }
    // The robot standing at (0, 0) sees the light fade as the source leaves.
    let p = Vector2::zeros();
    assert_eq!(field.value(10.0, p), 10.0);
    assert_eq!(field.value(20.0, p), 8.0);
    assert_eq!(field.value(30.0, p), 10.0 - 2.0 - 6.0);
}

#[test]
fn validation_names_the_field_and_rule() {
    let mut q = QuadraticField::seed_phase1();
    q.kx = 0.0;
    assert_eq!(q.validate(), Err(InvalidValue::new("kx", 0.0, "must be positive")));
    q.kx = 1.0;
    q.peak = f64::NAN;
    let e = q.validate().unwrap_err();
    assert_eq!(e.rule, "must be finite");
    assert_eq!(e.key(), "peak");

    let mut i = InverseSquareField::from_peak(1000.0, 0.0, 0.5, SourcePath::fixed(0.0, 0.0)).unwrap();
    assert_eq!(i.ambient, 0.0);
    i.height_m = 0.0;
    assert_eq!(i.validate().unwrap_err().key(), "height_m");
    i.height_m = 0.5;
    i.ambient = -1.0;
    assert_eq!(i.validate(), Err(InvalidValue::new("ambient", -1.0, "must not be negative")));
    let e = InverseSquareField::from_peak(1000.0, 1.0, 0.5, SourcePath::fixed(0.0, 0.0)).unwrap_err();
    assert_eq!(e, InvalidValue::new("ambient_fraction", 1, "must be in [0, 1)"));

    let empty = SourcePath::Waypoints { mode: WaypointMode::Jump, points: vec![] };
    assert_eq!(empty.validate(), Err(InvalidValue::new("points", "[]", "must have at least one entry")));
    assert_eq!(empty.position(3.0), Vector2::zeros());

    q.peak = 10.0;
    q.source = SourcePath::Waypoints {
        mode: WaypointMode::Linear,
        points: vec![Waypoint { t_s: 1.0, x_m: 0.0, y_m: 0.0 }, Waypoint { t_s: 1.0, x_m: 1.0, y_m: 0.0 }],
    };
    let e = Field::from(q).validate().unwrap_err();
    assert_eq!(e.key(), "source.points[1].t_s");
    assert_eq!(e.rule, "must be later than the previous entry's");
    assert_eq!(e.to_string(), "invalid config: `source.points[1].t_s` = 1: must be later than the previous entry's");
}

#[test]
fn fields_parse_from_toml() {
    let f: Field = toml::from_str(
        r#"
kind = "quadratic"
peak = 10.0
kx = 1.0
ky = 3.0
source = { kind = "fixed", x_m = 1.0, y_m = 1.0 }
"#,
    )
    .unwrap();
    assert_eq!(f, Field::from(QuadraticField::seed_phase1()));

    let f: Field = toml::from_str(
        r#"
kind = "inverse-square"
power = 237.5
height_m = 0.5
ambient = 50.0
[source]
kind = "waypoints"
mode = "linear"
points = [[0.0, 1.0, 1.0], [60.0, 3.0, 1.0]]
"#,
    )
    .unwrap();
    assert!(f.validate().is_ok());
    assert_eq!(f.source(30.0), Vector2::new(2.0, 1.0));
    assert!(close(f.value(0.0, Vector2::new(1.0, 1.0)), 1000.0, 1e-9));

    // Round trip.
    let text = toml::to_string(&f).unwrap();
    assert_eq!(toml::from_str::<Field>(&text).unwrap(), f);
}

#[test]
fn unknown_keys_are_rejected() {
    let bad_field = r#"
kind = "quadratic"
peak = 10.0
kx = 1.0
ky = 3.0
kz = 1.0
source = { kind = "fixed", x_m = 1.0, y_m = 1.0 }
"#;
    let e = toml::from_str::<Field>(bad_field).unwrap_err();
    assert!(e.to_string().contains("kz"), "{e}");
    let bad_source = r#"
kind = "quadratic"
peak = 10.0
kx = 1.0
ky = 3.0
source = { kind = "fixed", x_m = 1.0, y_m = 1.0, z_m = 0.0 }
"#;
    let e = toml::from_str::<Field>(bad_source).unwrap_err();
    assert!(e.to_string().contains("z_m"), "{e}");
}
