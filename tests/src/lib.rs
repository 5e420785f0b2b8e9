//! Shared helpers for the end-to-end tests: where the binaries are, and a stack per test.

use std::path::PathBuf;

use lightseek::stack::{MotorKind, StackConfig};
use lightseek_bus::ServiceNames;

/// `target/<profile>`, where cargo put the workspace's binaries next to the test's `deps/`.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    let deps = exe.parent().map(PathBuf::from).unwrap_or_default();
    deps.parent().map(PathBuf::from).unwrap_or(deps)
}

/// A stack configuration with its own bus prefix and run directory.
pub fn stack_config(name: &str, preset: &str, motor: MotorKind) -> StackConfig {
    let names = ServiceNames::unique(&format!("ls-e2e-{name}")).unwrap_or_else(|e| panic!("prefix: {e}"));
    let run_dir = std::env::temp_dir().join(names.prefix());
    StackConfig {
        bin_dir: bin_dir(),
        run_dir,
        prefix: names.prefix().to_owned(),
        motor,
        preset: preset.to_owned(),
        design: None,
        seed: Some(1),
        start_heading_rad: Some(0.7),
        faults: None,
        log_level: "info".to_owned(),
        timing: false,
    }
}

/// The tail of each process log, for a failure message.
pub fn logs(cfg: &StackConfig) -> String {
    let mut out = String::new();
    for p in lightseek::stack::Proc::ALL {
        let text = std::fs::read_to_string(cfg.log(p)).unwrap_or_default();
        let tail: Vec<&str> = text.lines().rev().take(15).collect();
        out.push_str(&format!("--- {} ---\n", p.binary()));
        for l in tail.into_iter().rev() {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}
