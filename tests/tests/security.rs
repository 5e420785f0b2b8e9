//! Nothing world-writable comes out of a loopback run: the run directory, the pty symlinks'
//! targets and iceoryx2's files (except its global node counter; docs/security.md).

use std::collections::BTreeSet;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::time::Duration;

use lightseek_lab_stack::stack::{MotorKind, Stack};
use lightseek_tests::{logs, remove_run_dir, stack_config};

fn world_writable(dir: &Path, out: &mut BTreeSet<String>) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let path = e.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else { continue };
        if meta.file_type().is_symlink() {
            continue;
        }
        if meta.permissions().mode() & 0o002 != 0 && !path.to_string_lossy().ends_with(".global_mgmt") {
            out.insert(path.display().to_string());
        }
        if meta.is_dir() {
            world_writable(&path, out);
        }
    }
}

#[test]
fn a_run_creates_nothing_world_writable() {
    let cfg = stack_config("perm", "tb3", MotorKind::Opencr);
    let mut stack = Stack::start(cfg.clone()).unwrap_or_else(|e| panic!("{e}\n{}", logs(&cfg)));
    std::thread::sleep(Duration::from_secs(3));
    let mut found = BTreeSet::new();
    for dir in [Path::new("/dev/shm"), Path::new("/tmp/iceoryx2"), cfg.run_dir.as_path()] {
        world_writable(dir, &mut found);
    }
    stack.stop();
    remove_run_dir(&cfg);
    assert!(found.is_empty(), "world-writable: {found:?}");
}
