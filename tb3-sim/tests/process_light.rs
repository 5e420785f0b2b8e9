//! The light port of the real binary: banner, then valid `$LUX` lines at the preset's rate,
//! carrying the field's value at the (stationary) sensor position.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod common;

use std::time::Duration;

use common::{Sim, open_port, read_for};
use lightseek_lux::{Event, LineParser, ParserConfig, Record};
use lightseek_sim::Preset;
use lightseek_world::PlantConfig;

/// The preset's sensor start point.
fn sensor_start(p: &Preset) -> [f64; 2] {
    match &p.world.plant {
        PlantConfig::Tb3 { x_m, y_m, .. } | PlantConfig::Holonomic { x_m, y_m } => [*x_m, *y_m],
    }
}

#[test]
fn banner_then_lines_at_the_preset_rate_with_the_field_value() {
    let preset = Preset::load("tb3").expect("preset");
    let rate_hz = 1.0 / preset.world.sensor.period_s;
    let [x, y] = sensor_start(&preset);
    let expected = preset.world.field.value(0.0, [x, y].into());

    let mut sim = Sim::start("opencr", &[]);
    let mut port = open_port(&sim.light);
    // Settle 0.5 s (the first chunk holds the banner), then count over 2 s.
    let settle = read_for(&mut port, Duration::from_millis(500));
    let counted = read_for(&mut port, Duration::from_secs(2));
    let status = sim.stop();
    assert!(status.success(), "{status:?}");

    let first: Vec<u8> = settle.iter().flat_map(|(_, b)| b.clone()).collect();
    assert!(
        first.starts_with(b"$LUXBOOT,"),
        "first bytes: {:?}",
        String::from_utf8_lossy(&first[..first.len().min(60)])
    );

    let mut parser = LineParser::new(ParserConfig::default());
    let mut values = Vec::new();
    let mut banners = 0;
    let mut rejects = 0;
    let mut settle_samples = 0;
    for (i, chunk) in [settle, counted].iter().enumerate() {
        for (_, bytes) in chunk {
            parser.push_bytes(bytes, &mut |e| match e {
                Event::Line(Record::Sample { value, .. }) => {
                    if i == 0 {
                        settle_samples += 1;
                    } else {
                        values.push(value);
                    }
                }
                Event::Line(Record::Boot { rate_hz: r, .. }) => {
                    banners += 1;
                    assert!((r - rate_hz).abs() < 1e-6, "banner rate {r}");
                }
                Event::Rejected(_) => rejects += 1,
                _ => {}
            });
        }
    }
    assert_eq!(banners, 1);
    assert_eq!(rejects, 0);
    assert!(settle_samples > 0);
    let n = values.len() as f64;
    let want = 2.0 * rate_hz;
    assert!((n - want).abs() <= 0.2 * want, "{n} lines in 2 s, expected {want} +-20 %");
    // 1 % noise: every value within 5 sigma, the mean within 1 %.
    let tol = 5.0 * preset.world.sensor.noise_rel * expected + 0.01;
    for v in &values {
        assert!((v - expected).abs() <= tol, "value {v} vs field {expected}");
    }
    let mean = values.iter().sum::<f64>() / n;
    assert!((mean - expected).abs() < 0.01 * expected, "mean {mean} vs {expected}");
}
