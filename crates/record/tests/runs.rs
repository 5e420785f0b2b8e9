//! The recorder in-process against publishers the test drives: a restarted daemon starts a
//! new run's file that begins with its first tick (and the inputs it was handed), a file past
//! its size cap goes on in the next part, the directory stays under its total cap, and every
//! file reads back.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::time::Duration;

use lightseek_bus::{EscTelemetry, LightSample, WheelState};
use lightseek_record::{InProcess, ValidRecordConfig};
use lightseek_testkit::bus::TestBus;

#[test]
fn a_restart_starts_a_run_and_the_size_cap_starts_parts() {
    let bus = TestBus::new("lightseek-test-record-runs");
    let dir = lightseek_testkit::temp_dir("lightseek-record-runs");
    let rec_dir = dir.path().join("rec");
    let cfg = ValidRecordConfig::in_process(
        bus.names().clone(),
        Some(rec_dir.clone()),
        None,
        Some("preset = \"tb3\"\n".into()),
    )
    .with_caps(100_000, 10_000_000);
    let rec = InProcess::start(cfg, Duration::from_secs(20)).unwrap();
    let light = bus.publish(bus.names().light());
    let wheels = bus.publish(bus.names().wheel_state());
    let telemetry = bus.publish(bus.names().telemetry());
    // Two daemon runs: ticks 1..=n, then 1..=n again, each handed one new sample.
    let n = 1000_u64;
    let mut sent = 0_u64;
    for run in 0..2_u64 {
        for tick in 1..=n {
            let s = light
                .send(LightSample { t_read_ns: 1_000 + sent, value: 100.0 + tick as f64, ..LightSample::zeroed() })
                .unwrap();
            let w = wheels
                .send(WheelState { t_ns: 1_000 + sent, left_ticks: tick as i32, ..WheelState::zeroed() })
                .unwrap();
            let t = EscTelemetry {
                tick,
                t_tick_ns: 2_000 + sent,
                t0_ns: 500 + run,
                light_seq: s,
                light_count: 1,
                wheel_seq: w,
                a_x: 0.1 + tick as f64 * 1e-3,
                ..EscTelemetry::zeroed()
            };
            telemetry.send(t).unwrap();
            sent += 1;
            if tick % 4 == 0 {
                // 400 Hz, 4 times the daemon's rate: the recorder keeps up on a loaded machine.
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        std::thread::sleep(Duration::from_millis(300));
    }
    std::thread::sleep(Duration::from_millis(300)); // the recorder drains what is left
    let counts = rec.finish().unwrap();
    assert_eq!(counts.telemetry.recorded, 2 * n, "{counts:?}");

    let files: Vec<PathBuf> = lightseek_record::files::recordings(&rec_dir).into_iter().map(|(p, _)| p).collect();
    let names: Vec<String> = files.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    let runs: Vec<&str> = names.iter().map(|n| &n[n.len() - 11..n.len() - 8]).collect();
    assert!(runs.contains(&"001") && runs.contains(&"002"), "{names:?}");
    assert!(names.iter().any(|n| n.ends_with("-02.mcap")), "the size cap made a second part: {names:?}");
    let mut total = 0;
    let mut first_ticks = Vec::new();
    for f in &files {
        let rec = lightseek_record::open(f).unwrap();
        assert!(rec.truncated.is_none(), "{f:?}: {:?}", rec.truncated);
        assert!(std::fs::metadata(f).unwrap().len() < 250_000, "{f:?} far past its cap");
        assert_eq!(rec.daemon_config(), Some("preset = \"tb3\"\n"));
        total += rec.telemetry.len();
        // Log times are Unix-epoch: the payload's monotonic stamp plus the file's offset.
        let offset: i128 = rec.metadata["clock_offset_ns"].parse().unwrap();
        let anchor_unix: u64 = rec.metadata["clock_anchor_unix_ns"].parse().unwrap();
        assert!(anchor_unix > 1_700_000_000_000_000_000, "{:?}", rec.metadata);
        let bytes = std::fs::read(f).unwrap();
        let mut stamped = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert_eq!(m.publish_time, m.log_time);
            if m.channel.topic == lightseek_record::topics::TELEMETRY {
                let t = <EscTelemetry as lightseek_record::json::Recorded>::decode(&m.data).unwrap();
                assert_eq!(i128::from(m.log_time), i128::from(t.t_ns) + offset, "{f:?} tick {}", t.tick);
                stamped += 1;
            }
        }
        assert_eq!(stamped, rec.telemetry.len());
        if f.to_string_lossy().ends_with("-01.mcap") {
            first_ticks.push(rec.telemetry.first().map(|t| t.tick));
            // The run's first tick finds the sample it was handed in the same file.
            let t = rec.telemetry[0];
            assert!(rec.light.iter().any(|s| s.seq == t.light_seq), "{f:?}");
            assert!(rec.wheel_state.iter().any(|w| w.seq == t.wheel_seq), "{f:?}");
        }
    }
    assert_eq!(first_ticks, vec![Some(1), Some(1)], "each run's first file starts at tick 1");
    assert_eq!(total as u64, 2 * n);
}
