//! tracing to stderr, in a form journald reads well.

use tracing_subscriber::EnvFilter;

/// Installs the subscriber once. `RUST_LOG` overrides `default_level`. Under systemd
/// (`JOURNAL_STREAM` set) the output has no colours and no timestamps: the journal adds its own.
pub fn init(default_level: &str) {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default_level));
    let under_journal = std::env::var_os("JOURNAL_STREAM").is_some();
    let builder = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_target(false);
    let installed = if under_journal {
        builder.with_ansi(false).without_time().try_init()
    } else {
        builder.with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr())).try_init()
    };
    // "Already set" is fine: tests may run several processes' skeletons in one binary.
    if installed.is_err() {
        tracing::debug!("a tracing subscriber was already installed; keeping it");
    }
}
