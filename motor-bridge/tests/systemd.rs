//! sd_notify: READY once the device check passed, WATCHDOG only while cycles succeed,
//! STOPPING on exit (a datagram socket plays systemd).

mod common;

use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

use common::{Bus, FakeDevice, args, spawn_bridge_with_env};
use lightseek_dxl::table::opencr;
use lightseek_emu::MotorFaults;
use lightseek_testkit::OrPanic;

/// Messages received within `window`.
fn collect(socket: &UnixDatagram, window: Duration) -> Vec<String> {
    let end = Instant::now() + window;
    let mut out = Vec::new();
    let mut buf = [0u8; 512];
    while Instant::now() < end {
        if let Ok(n) = socket.recv(&mut buf) {
            out.push(String::from_utf8_lossy(&buf[..n]).into_owned());
        }
    }
    out
}

fn count(messages: &[String], what: &str) -> usize {
    messages.iter().filter(|m| m.lines().any(|l| l == what)).count()
}

#[test]
fn ready_after_the_device_check_watchdog_only_while_healthy_stopping_at_exit() {
    let device = FakeDevice::opencr(opencr::MODEL);
    let bus = Bus::new();
    let socket_path = device.dir().join("notify.sock");
    let socket = UnixDatagram::bind(&socket_path).or_panic("bind notify socket");
    socket.set_read_timeout(Some(Duration::from_millis(20))).or_panic("timeout");
    let path = socket_path.to_str().or_panic("path");
    // 400 ms watchdog: the bridge pings every 200 ms while healthy.
    let env = [("NOTIFY_SOCKET", path), ("WATCHDOG_USEC", "400000")];
    let mut bridge = spawn_bridge_with_env(device.dir(), &args(&device, &bus, "opencr"), &env);

    let healthy = collect(&socket, Duration::from_millis(1500));
    assert_eq!(count(&healthy, "READY=1"), 1, "{healthy:?}; log:\n{}", bridge.stderr_text());
    let torque_on = device.records().iter().position(|r| r.is_write(149, &[1]));
    assert!(torque_on.is_some(), "READY before the device was set up");
    assert!(count(&healthy, "WATCHDOG=1") >= 2, "{healthy:?}");

    device.set_fault(MotorFaults::SILENT);
    // Let a ping already due go out, then listen to a failing stretch.
    let _ = collect(&socket, Duration::from_millis(250));
    let failing = collect(&socket, Duration::from_millis(600));
    assert_eq!(count(&failing, "WATCHDOG=1"), 0, "pinged while failing: {failing:?}");
    device.set_fault(MotorFaults::NONE);
    let recovered = collect(&socket, Duration::from_millis(800));
    assert!(count(&recovered, "WATCHDOG=1") >= 1, "no pings after recovery: {recovered:?}");

    bridge.terminate();
    let status = bridge.wait_timeout(Duration::from_secs(5)).or_panic("no exit");
    assert_eq!(status.code(), Some(0));
    let last = collect(&socket, Duration::from_millis(200));
    assert_eq!(count(&last, "STOPPING=1"), 1, "{last:?}");
}
