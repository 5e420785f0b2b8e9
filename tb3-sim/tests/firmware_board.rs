//! The shipped sketches on the emulated Uno (firmware/sim/avr-board.c on libsimavr), read
//! by the sensor-driver's own parser: clean lines at the datasheet's rate, and the firmware
//! defects the fake sensor cannot show (it formats lines with the Rust formatter, at the
//! preset's rate, from the world's value): each defect is a test build, a copy of the
//! shipped sketch with one edit, never the shipped sketch.
//!
//! Needs gcc-avr, avr-libc, arduino-core-avr and libsimavr-dev (scripts/setup.sh). Without
//! them the tests say so and pass, except under CI (`CI` set), which installs them.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use lightseek_lux::{Event, LineParser, ParserConfig, ParserStats, Record};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_owned()
}

/// `target/firmware`, where tb3-sim looks by default.
fn out_dir() -> PathBuf {
    lightseek_testkit::process::bin_dir().parent().unwrap().join("firmware")
}

/// True if the AVR toolchain and libsimavr are installed; false (after saying so) if not,
/// outside CI.
fn toolchain() -> bool {
    let have = ["/usr/bin/avr-gcc", "/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h"]
        .iter()
        .chain(["/usr/include/simavr/sim_avr.h"].iter())
        .all(|p| Path::new(p).exists());
    if !have {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must install gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev (scripts/setup.sh)"
        );
        eprintln!("SKIPPED: gcc-avr / arduino-core-avr / libsimavr-dev not installed (scripts/setup.sh installs them)");
    }
    have
}

/// Runs scripts/build-firmware.sh with `args`, one build at a time (a file lock: tests run
/// in parallel processes).
fn build(args: &[&str]) {
    let out = out_dir();
    std::fs::create_dir_all(&out).unwrap();
    let lock = std::fs::File::create(out.join(".build.lock")).unwrap();
    // flock(2): released when `lock` closes.
    lock.lock().unwrap();
    let status = Command::new(root().join("scripts/build-firmware.sh"))
        .arg("--out")
        .arg(&out)
        .args(args)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "scripts/build-firmware.sh {args:?} failed");
}

/// A test build: the shipped sketch with `from` replaced by `to` (which must be there),
/// built as `out/<name>/<sketch>.elf`.
fn defect_build(sketch: &str, name: &str, from: &str, to: &str) -> PathBuf {
    let src = root().join("firmware").join(sketch).join(format!("{sketch}.ino"));
    let text = std::fs::read_to_string(&src).unwrap();
    assert!(text.contains(from), "{} no longer contains {from:?}: update the defect", src.display());
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join(sketch)).unwrap();
    std::fs::write(dir.path().join(sketch).join(format!("{sketch}.ino")), text.replacen(from, to, 1)).unwrap();
    build(&["--no-sim", "--src", dir.path().to_str().unwrap(), "--sketch", sketch, "--name", name]);
    out_dir().join(name).join(format!("{sketch}.elf"))
}

fn shipped(sketch: &str) -> PathBuf {
    build(&[]);
    out_dir().join(sketch).join(format!("{sketch}.elf"))
}

/// Runs `elf` for `secs` simulated seconds as fast as the machine goes, seeing `lux`.
fn run_board(elf: &Path, secs: f64, lux: f64, extra: &[&str]) -> Vec<u8> {
    build(&[]);
    let out = Command::new(out_dir().join("avr-board"))
        .arg("--elf")
        .arg(elf)
        .args(["--uart-stdout", "--speed", "max", "--duration", &secs.to_string(), "--lux", &lux.to_string()])
        .args(extra)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(out.status.success(), "avr-board failed: {}", String::from_utf8_lossy(&out.stderr));
    out.stdout
}

#[derive(Debug, Default)]
struct Parsed {
    /// `(seq, device_ms, value)` of each sample.
    samples: Vec<(u32, u32, f64)>,
    errors: Vec<u32>,
    banners: Vec<(String, f64)>,
    stats: ParserStats,
}

/// What the sensor-driver's parser makes of the board's bytes.
fn parse(bytes: &[u8]) -> Parsed {
    let mut parser = LineParser::new(ParserConfig::default());
    let mut p = Parsed::default();
    parser.push_bytes(bytes, &mut |e| match e {
        Event::Line(Record::Sample { seq, device_ms, value }) => p.samples.push((seq, device_ms, value)),
        Event::Line(Record::DeviceError { code, .. }) => p.errors.push(code),
        Event::Line(Record::Boot { kind, rate_hz, .. }) => p.banners.push((kind.as_wire().to_owned(), rate_hz)),
        _ => {}
    });
    p.stats = *parser.stats();
    p
}

/// Sample-to-sample intervals from the device's own clock [ms].
fn intervals_ms(p: &Parsed) -> Vec<f64> {
    p.samples.windows(2).map(|w| f64::from(w[1].1.wrapping_sub(w[0].1))).collect()
}

#[test]
fn the_shipped_bh1750_sketch_streams_clean_lines_at_the_low_resolution_rate() {
    if !toolchain() {
        return;
    }
    let p = parse(&run_board(&shipped("bh1750"), 5.0, 412.0, &[]));
    assert_eq!(p.stats.rejected_total(), 0, "{:?}", p.stats);
    assert_eq!(p.banners, vec![("BH1750".to_owned(), 62.5)]);
    // 16 ms slots for 5 s, less the start (boot, the first 24 ms conversion).
    assert!((300..=313).contains(&p.samples.len()), "{} samples", p.samples.len());
    let gaps = intervals_ms(&p);
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    assert!((mean - 16.0).abs() < 0.1, "mean interval {mean} ms");
    // 412 lx x 1.2 = 494.4 counts, low resolution keeps multiples of 4: 492 / 1.2 = 410.
    for (_, _, v) in &p.samples {
        assert!((v - 410.0).abs() < 1e-9, "{v}");
    }
}

#[test]
fn the_shipped_photodiode_sketch_streams_the_a0_voltage_at_100_hz() {
    if !toolchain() {
        return;
    }
    // 500 lx x 4 mV/lx = 2.0 V: 2.0 / 5.0 x 1024 = 409.6, the ADC truncates to 409.
    let p = parse(&run_board(&shipped("photodiode"), 5.0, 500.0, &[]));
    assert_eq!(p.stats.rejected_total(), 0, "{:?}", p.stats);
    assert_eq!(p.banners, vec![("PHOTODIODE".to_owned(), 100.0)]);
    assert!((495..=501).contains(&p.samples.len()), "{} samples", p.samples.len());
    for (_, _, v) in &p.samples {
        assert!((408.0..=410.0).contains(v), "{v}");
    }
}

#[test]
fn a_checksum_that_includes_the_dollar_is_caught() {
    if !toolchain() {
        return;
    }
    let elf = defect_build(
        "bh1750",
        "defect-checksum",
        "for (uint8_t i = 1; i < lineLen; i++)",
        "for (uint8_t i = 0; i < lineLen; i++)",
    );
    let p = parse(&run_board(&elf, 1.0, 412.0, &[]));
    assert!(p.samples.is_empty() && p.banners.is_empty(), "{p:?}");
    assert!(p.stats.bad_checksum >= 60, "{:?}", p.stats);
}

#[test]
fn the_first_read_before_the_first_conversion_is_caught() {
    if !toolchain() {
        return;
    }
    // The sketch waits for the first conversion after starting the sensor; without the
    // wait, the first sample is the data register's power-on 0.
    let elf = defect_build("bh1750", "defect-no-wait", "    delay(BH1750_MAX_CONVERSION_MS);\n", "");
    let p = parse(&run_board(&elf, 0.5, 412.0, &[]));
    assert_eq!(p.samples.first().map(|s| s.2), Some(0.0), "{:?}", &p.samples[..3.min(p.samples.len())]);
    let ok = parse(&run_board(&shipped("bh1750"), 0.5, 412.0, &[]));
    assert!(ok.samples.iter().all(|s| s.2 > 400.0), "{:?}", &ok.samples[..3]);
}

#[test]
fn the_old_high_resolution_default_is_too_slow_for_the_tb3_preset() {
    if !toolchain() {
        return;
    }
    build(&["--no-sim", "--sketch", "bh1750", "--name", "bh1750-highres", "-DBH1750_LOW_RES=0"]);
    let elf = out_dir().join("bh1750-highres/bh1750.elf");
    let p = parse(&run_board(&elf, 3.0, 412.0, &[]));
    let gaps = intervals_ms(&p);
    // The tb3 preset's daemon stops after 3 sample periods of 20 ms without a sample.
    let stale_ms = 60.0;
    assert!(!gaps.is_empty() && gaps.iter().all(|g| *g > stale_ms), "{gaps:?}");
    assert_eq!(p.banners, vec![("BH1750".to_owned(), 8.33)]);
}

#[test]
fn the_sample_clock_survives_the_millis_wrap_and_a_wrap_unsafe_comparison_is_caught() {
    if !toolchain() {
        return;
    }
    // millis() starts 2 s before it wraps at 2^32 ms (49.7 days on a real board).
    let poke = ["--poke", "timer0_millis=4294965296"];
    let ok = parse(&run_board(&shipped("bh1750"), 4.0, 412.0, &poke));
    assert_eq!(ok.stats.rejected_total() + ok.stats.resets(), 0, "{:?}", ok.stats);
    assert!(ok.samples.iter().any(|s| s.1 < 2000) && ok.samples.iter().any(|s| s.1 > 4_294_960_000));
    let gaps = intervals_ms(&ok);
    assert!(gaps.iter().all(|g| (14.0..=18.0).contains(g)), "{gaps:?}");

    let elf =
        defect_build("bh1750", "defect-wrap", "if ((int32_t)(now - nextSampleMs) < 0) {", "if (now < nextSampleMs) {");
    let bad = parse(&run_board(&elf, 4.0, 412.0, &poke));
    let gaps = intervals_ms(&bad);
    // At the wrap the defect sends a burst of samples 1-3 ms apart, then nothing for ~70 ms
    // (more than the tb3 daemon's 60 ms stale limit): the robot would stop every 49.7 days.
    assert!(gaps.iter().any(|g| *g < 8.0), "no burst at the wrap: {gaps:?}");
    assert!(gaps.iter().any(|g| *g > 60.0), "no hole at the wrap: {gaps:?}");
}

#[test]
fn the_sensor_key_names_the_board_and_refuses_anything_else() {
    use lightseek_tb3_sim::config::{FileConfig, SensorSource};
    use lightseek_tb3_sim::firmware_board::Sketch;
    let with = |sensor: &str| FileConfig {
        light_port: Some("/tmp/l".into()),
        motor_port: Some("/tmp/m".into()),
        sensor: Some(sensor.to_owned()),
        ..FileConfig::default()
    };
    assert_eq!(with("firmware-photodiode").validate().unwrap().sensor, SensorSource::Firmware(Sketch::Photodiode));
    assert_eq!(with("firmware-bh1750").validate().unwrap().sensor, SensorSource::Firmware(Sketch::Bh1750));
    assert_eq!(with("fake").validate().unwrap().sensor, SensorSource::Fake);
    let err = with("bh1750").validate().unwrap_err().to_string();
    assert!(err.contains("sensor") && err.contains("firmware-bh1750"), "{err}");
}

#[test]
fn the_photodiode_sample_clock_survives_the_micros_wrap() {
    if !toolchain() {
        return;
    }
    // micros() wraps every 2^32 us (71.6 minutes on a real board): timer 0 overflows 1.024 ms
    // apart and 2^22 of them make the wrap; the poke puts it 1000 overflows (1.02 s) before.
    let poke = ["--poke", "timer0_overflow_count=4193304"];
    let p = parse(&run_board(&shipped("photodiode"), 3.0, 500.0, &poke));
    assert_eq!(p.stats.rejected_total() + p.stats.resets(), 0, "{:?}", p.stats);
    // The poke lands 1 ms after boot, after setup() took its first micros(): to the sketch
    // the clock stepped back 1.02 s, and it waits for it (one gap of ~1020 ms, timed by the
    // unpoked millis()), which ends as micros() wraps. From the wrap on: 10 ms apart.
    let gaps = intervals_ms(&p);
    let long: Vec<usize> = (0..gaps.len()).filter(|i| gaps[*i] > 11.0).collect();
    assert_eq!(long.len(), 1, "{gaps:?}");
    assert!((1000.0..=1040.0).contains(&gaps[long[0]]), "{gaps:?}");
    let after = &gaps[long[0] + 1..];
    assert!(after.len() >= 190, "{} samples after the wrap", after.len());
    assert!(after.iter().all(|g| (9.0..=11.0).contains(g)), "{after:?}");
}
