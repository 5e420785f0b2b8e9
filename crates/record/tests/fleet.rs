//! The fleet in the live view and the recording (issue 26): every `fleet_peer` record the
//! fleet link publishes becomes one scene entity per robot on `/fleet/peers`, in the `odom`
//! frame where this robot's own pose and path are drawn, so one 3D panel shows the whole fleet.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use lightseek_bus::{FleetPeer, PeerFlags};
use lightseek_record::{InProcess, ValidRecordConfig, topics};
use lightseek_testkit::bus::TestBus;

#[test]
fn each_peer_is_drawn_in_the_robots_scene() {
    let bus = TestBus::new("lightseek-test-record-fleet");
    let dir = lightseek_testkit::temp_dir("lightseek-record-fleet");
    let rec_dir = dir.path().join("rec");
    let cfg = ValidRecordConfig::in_process(bus.names().clone(), Some(rec_dir.clone()), None, None);
    let rec = InProcess::start(cfg, Duration::from_secs(20)).unwrap();
    let peers = bus.publish(bus.names().fleet_peer());
    let t = lightseek_runtime::clock::monotonic_ns();
    for k in 0..6_u64 {
        let id = 2 + (k % 2) as u32;
        let p = FleetPeer {
            t_ns: t + k * 50_000_000,
            robot_id: id,
            x_m: 1.0,
            y_m: if id == 2 { -1.0 } else { 1.0 },
            pos_bound_m: 0.04,
            flags: PeerFlags::POSITION_VALID,
            ..FleetPeer::zeroed()
        };
        peers.send(p).unwrap();
    }
    std::thread::sleep(Duration::from_millis(300));
    let counts = rec.finish().unwrap();
    assert_eq!((counts.fleet_peers.recorded, counts.fleet_peers.lost), (6, 0), "{counts:?}");
    let files = lightseek_record::files::recordings(&rec_dir);
    let bytes = std::fs::read(&files[0].0).unwrap();
    let mut ids = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == topics::FLEET {
            let schema = m.channel.schema.as_ref().unwrap();
            assert_eq!(schema.name, "foxglove.SceneUpdate");
            // The entity id and frame are plain strings in the protobuf: find them.
            let text = String::from_utf8_lossy(&m.data).into_owned();
            assert!(text.contains("odom"), "frame");
            ids.push(if text.contains("robot-2") {
                2
            } else if text.contains("robot-3") {
                3
            } else {
                0
            });
        }
    }
    assert_eq!(ids, [2, 3, 2, 3, 2, 3]);
}
