//! The recorder records the operating modes' topics (docs/operating.md) as it records every
//! other: the daemon's mode, every request and every manual command as sent (a refused NaN
//! too), each decodable from its channel; and the motor bridge's battery.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use lightseek_bus::{Battery, CommandSource, ManualCommand, ModeAction, ModeRequest, ModeState, OperatingMode};
use lightseek_record::json::Recorded;
use lightseek_record::{InProcess, ValidRecordConfig, topics};
use lightseek_testkit::bus::TestBus;

#[test]
fn the_mode_topics_are_recorded_and_decode() {
    let bus = TestBus::new("lightseek-test-record-modes");
    let dir = lightseek_testkit::temp_dir("lightseek-record-modes");
    let rec_dir = dir.path().join("rec");
    let cfg = ValidRecordConfig::in_process(bus.names().clone(), Some(rec_dir.clone()), None, None);
    let rec = InProcess::start(cfg, Duration::from_secs(20)).unwrap();
    let modes = bus.publish(bus.names().mode());
    let requests = bus.publish(bus.names().mode_request());
    let manual = bus.publish(bus.names().manual_cmd());
    let battery = bus.publish(bus.names().battery());
    let t = lightseek_runtime::clock::monotonic_ns();
    for k in 0..5_u64 {
        modes.send(ModeState { t_ns: t + k, mode: OperatingMode::Paused.code(), ..ModeState::zeroed() }).unwrap();
    }
    requests.send(ModeRequest::new(ModeAction::Start, CommandSource::Cli, 77, t)).unwrap();
    manual.send(ManualCommand::new(CommandSource::Ros2, f64::NAN, 0.5, t)).unwrap();
    manual.send(ManualCommand::new(CommandSource::Ros2, 0.1, 0.5, t + 1)).unwrap();
    for v in [12.1, 11.9] {
        battery.send(Battery { seq: 0, t_ns: t, voltage_v: v, charge_percent: 80.0 }).unwrap();
    }
    std::thread::sleep(Duration::from_millis(300));
    let counts = rec.finish().unwrap();
    assert_eq!((counts.modes.recorded, counts.mode_requests, counts.manual_commands), (5, 1, 2), "{counts:?}");
    assert_eq!((counts.battery.recorded, counts.battery.lost), (2, 0), "{counts:?}");

    let files = lightseek_record::files::recordings(&rec_dir);
    assert_eq!(files.len(), 1, "{files:?}");
    let rec = lightseek_record::open(&files[0].0).unwrap();
    assert_eq!(rec.counts.get(topics::MODE), Some(&5), "{:?}", rec.counts);
    let bytes = std::fs::read(&files[0].0).unwrap();
    let (mut req, mut cmds, mut volts) = (Vec::new(), Vec::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            topics::MODE_REQUEST => req.push(ModeRequest::decode(&m.data).unwrap()),
            topics::MANUAL_CMD => cmds.push(ManualCommand::decode(&m.data).unwrap()),
            topics::BATTERY => volts.push(Battery::decode(&m.data).unwrap().voltage_v),
            topics::MODE => {
                let schema = m.channel.schema.as_ref().unwrap();
                assert_eq!((schema.name.as_str(), schema.encoding.as_str()), ("lightseek::ModeState", "jsonschema"));
            }
            _ => {}
        }
    }
    assert_eq!((req.len(), req[0].request_id, req[0].action), (1, 77, ModeAction::Start.code()));
    assert_eq!(cmds.len(), 2);
    assert!(cmds[0].linear_mps.is_nan(), "the refused NaN is recorded as sent");
    assert_eq!((cmds[1].linear_mps, cmds[1].angular_radps), (0.1, 0.5));
    assert_eq!(volts, [12.1, 11.9]);
}
