//! Startup failures: each ends the process with its documented exit code and a message that
//! names the culprit.

mod common;

use std::time::Duration;

use common::{Bus, FakeDevice, args, spawn_bridge};
use lightseek_dxl::table::opencr;
use lightseek_emu::MotorFaults;
use lightseek_testkit::OrPanic;
use lightseek_testkit::process::TestProcess;

const TIMEOUT: Duration = Duration::from_secs(10);

fn exit_code(bridge: &mut TestProcess) -> Option<i32> {
    bridge.wait_timeout(TIMEOUT).or_panic("bridge did not exit").code()
}

#[test]
fn a_wrong_model_number_exits_3() {
    let device = FakeDevice::opencr(0x1234);
    let bus = Bus::new();
    let mut bridge = spawn_bridge(device.dir(), &args(&device, &bus, "opencr"));
    assert_eq!(exit_code(&mut bridge), Some(3), "log:\n{}", bridge.stderr_text());
    let log = bridge.stderr_text();
    assert!(log.contains("model number 0x1234, expected 0x5000"), "{log}");
    assert!(log.contains(device.path().to_str().or_panic("path")), "{log}");
    assert!(!device.records().iter().any(|r| r.is_write(149, &[1])), "torque enabled on a wrong device");
}

#[test]
fn a_silent_device_exits_3() {
    let device = FakeDevice::opencr(opencr::MODEL);
    device.set_fault(MotorFaults::SILENT);
    let bus = Bus::new();
    let mut bridge = spawn_bridge(device.dir(), &args(&device, &bus, "opencr"));
    assert_eq!(exit_code(&mut bridge), Some(3), "log:\n{}", bridge.stderr_text());
    assert!(bridge.stderr_text().contains("no reply from id 200"), "{}", bridge.stderr_text());
}

#[test]
fn a_missing_port_exits_3_naming_it() {
    let dir = lightseek_testkit::temp_dir("motor-bridge-startup");
    let port = dir.path().join("no-such-port");
    let bus = Bus::new();
    let port_s = port.to_str().or_panic("path");
    let mut bridge = spawn_bridge(dir.path(), &["--port", port_s, "--prefix", bus.prefix()]);
    assert_eq!(exit_code(&mut bridge), Some(3), "log:\n{}", bridge.stderr_text());
    assert!(bridge.stderr_text().contains(&format!("cannot open serial port {port_s}")), "{}", bridge.stderr_text());
}

#[test]
fn bad_config_keys_and_values_exit_2_naming_the_key() {
    let dir = lightseek_testkit::temp_dir("motor-bridge-startup");
    let cases = [
        ("perod_ms = 5\n", "perod_ms"),
        ("[serial]\nbaud = 0\n", "serial.baud"),
        ("mode = \"can-bus\"\n", "can-bus"),
        ("[limits]\nmax_wheel_radps = 0.0\n", "limits.max_wheel_radps"),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let file = dir.path().join(format!("bad{i}.toml"));
        std::fs::write(&file, text).or_panic("write config");
        let mut bridge = spawn_bridge(dir.path(), &["--config", file.to_str().or_panic("path")]);
        assert_eq!(exit_code(&mut bridge), Some(2), "{text}: log:\n{}", bridge.stderr_text());
        assert!(bridge.stderr_text().contains(key), "{text}: {}", bridge.stderr_text());
    }
    let mut bridge = spawn_bridge(dir.path(), &["--cmd-timeout-ms", "0"]);
    assert_eq!(exit_code(&mut bridge), Some(2));
    assert!(bridge.stderr_text().contains("`cmd_timeout_ms`"), "{}", bridge.stderr_text());
    let mut bridge = spawn_bridge(dir.path(), &["--config", "/nonexistent/bridge.toml"]);
    assert_eq!(exit_code(&mut bridge), Some(2));
    assert!(bridge.stderr_text().contains("/nonexistent/bridge.toml"), "{}", bridge.stderr_text());
}
