//! Temporary directories for a test's files (configs, logs, outputs), removed when the
//! handle is dropped, even when the test panics.

use crate::or_panic::OrPanic;

pub use tempfile::TempDir;

/// A fresh directory in the system temp dir whose name starts with `label` (so a leftover
/// says which test made it).
#[track_caller]
pub fn temp_dir(label: &str) -> TempDir {
    tempfile::Builder::new().prefix(&format!("{label}-")).tempdir().or_panic(&format!("temp dir for {label}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dir_is_named_and_removed_on_drop() {
        let dir = temp_dir("testkit-temp");
        let path = dir.path().to_path_buf();
        assert!(path.file_name().is_some_and(|n| n.to_string_lossy().starts_with("testkit-temp-")));
        crate::ok(std::fs::write(path.join("f"), "x"));
        drop(dir);
        assert!(!path.exists());
    }
}
