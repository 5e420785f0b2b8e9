//! Shared helpers for the end-to-end tests: a stack per test, and its logs for a failure
//! message. Where the binaries are, and the process, bus and wait helpers, come from
//! lightseek-testkit.

use lightseek_lab_stack::stack::{MotorKind, Scheduling, Stack, StackConfig, StackError, StackOptions};
use lightseek_testkit::bus::unique_names;
use lightseek_testkit::process::bin_dir;

/// A stack configuration with its own bus prefix and run directory.
pub fn stack_config(name: &str, preset: &str, motor: MotorKind) -> StackConfig {
    let names = unique_names(&format!("ls-e2e-{name}"));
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

/// Starts the stack as deployed: SCHED_FIFO at the units' priorities where the OS permits
/// (root, as CI runs), so other tests and builds on a loaded two-core machine cannot starve
/// it. For the tests that judge real-time bounds; [`Stack::fifo_refused`] says when it ran
/// under the normal scheduler instead.
pub fn start_as_deployed(cfg: &StackConfig) -> Result<Stack, StackError> {
    Stack::start_with(cfg.clone(), StackOptions { scheduling: Scheduling::AsDeployed, ..StackOptions::default() })
}

/// The process' segment in `lightseek status`' health lines (`daemon`, `motor_bridge`, ...).
pub fn health_segment(p: lightseek_lab_stack::stack::Proc) -> &'static str {
    use lightseek_lab_stack::stack::Proc;
    match p {
        Proc::Sim => "sim",
        Proc::MotorBridge => "motor_bridge",
        Proc::SensorDriver => "sensor_driver",
        Proc::Daemon => "daemon",
    }
}

/// The tail of each process log, for a failure message.
pub fn logs(cfg: &StackConfig) -> String {
    let mut out = String::new();
    for p in lightseek_lab_stack::stack::Proc::ALL {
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

/// Removes the run directory after a test (best effort: a leftover in the temp dir fails
/// no test).
pub fn remove_run_dir(cfg: &StackConfig) {
    std::fs::remove_dir_all(&cfg.run_dir).ok();
}
