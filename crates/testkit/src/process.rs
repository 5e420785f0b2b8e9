//! A workspace binary as a child process of a test: found in the target dir by name,
//! started with a clean environment, its output captured, signalled, waited for with a
//! timeout, and stopped when the handle is dropped, so no test (passing or panicking)
//! leaves a process behind.
//!
//! ```no_run
//! use std::time::Duration;
//! use lightseek_testkit::process::Spawn;
//!
//! let mut daemon = Spawn::bin("lightseekd").args(["--prefix", "t-1", "--log-level", "warn"]).spawn();
//! daemon.terminate();
//! let status = daemon.wait_timeout(Duration::from_secs(5));
//! assert_eq!(status.and_then(|s| s.code()), Some(0), "{}", daemon.stderr_text());
//!
//! let help = Spawn::bin("lightseekd").arg("--help").run(Duration::from_secs(10));
//! assert_eq!(help.code(), Some(0));
//! assert!(help.stdout.contains("--rate-hz"));
//! ```

use std::ffi::OsStr;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use rustix::process::{Pid, Signal, kill_process};

use crate::or_panic::OrPanic;
use crate::wait::{Deadline, try_wait_until};

/// Variables a child must not inherit from the test's own environment (a test run under
/// systemd, or with `RUST_LOG` set): a test that wants one sets it with [`Spawn::env`].
pub const SCRUBBED_ENV: [&str; 5] = ["NOTIFY_SOCKET", "WATCHDOG_USEC", "WATCHDOG_PID", "LISTEN_FDS", "RUST_LOG"];

/// How long [`Drop`] waits after SIGTERM before SIGKILL, unless [`Spawn::stop_grace`] says.
pub const DEFAULT_STOP_GRACE: Duration = Duration::from_secs(5);

/// `target/<profile>`, where cargo puts the workspace's binaries next to the test's `deps/`.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    let deps = exe.parent().map(PathBuf::from).unwrap_or_default();
    deps.parent().map(PathBuf::from).unwrap_or(deps)
}

/// The path of the workspace binary `name`: nextest's `NEXTEST_BIN_EXE_<name>` where it
/// sets one, else `name` in [`bin_dir`]. A binary of another package must have been built
/// (`cargo build --bins`); cargo builds the test's own package's binaries itself.
pub fn bin_path(name: &str) -> PathBuf {
    let vars = [format!("NEXTEST_BIN_EXE_{name}"), format!("NEXTEST_BIN_EXE_{}", name.replace('-', "_"))];
    vars.iter().find_map(std::env::var_os).map_or_else(|| bin_dir().join(name), PathBuf::from)
}

/// Where a child's stdout or stderr goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Output {
    /// Discarded.
    Null,
    /// The test's own (shown by the harness on failure).
    Inherit,
    /// Kept in memory by a reader thread; read it with `stdout_text`/`stderr_text`.
    Buffer,
    /// Written to this file (created or truncated); read back the same way.
    File(PathBuf),
}

/// A child process to start: a builder over [`Command`] with the test defaults
/// (stdin null, stdout and stderr buffered, [`SCRUBBED_ENV`] removed).
#[derive(Debug)]
pub struct Spawn {
    cmd: Command,
    name: String,
    stdin_piped: bool,
    stdout: Output,
    stderr: Output,
    grace: Duration,
}

impl Spawn {
    /// The workspace binary `name` (see [`bin_path`]).
    pub fn bin(name: &str) -> Self {
        Self::path(bin_path(name))
    }

    /// The executable at `path` (e.g. `env!("CARGO_BIN_EXE_x")`, or `current_exe()` to run
    /// the test binary itself as a helper process).
    pub fn path(path: impl AsRef<Path>) -> Self {
        let path = path.as_ref();
        let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        let mut cmd = Command::new(path);
        for var in SCRUBBED_ENV {
            cmd.env_remove(var);
        }
        Self {
            cmd,
            name,
            stdin_piped: false,
            stdout: Output::Buffer,
            stderr: Output::Buffer,
            grace: DEFAULT_STOP_GRACE,
        }
    }

    /// Adds one argument.
    pub fn arg(mut self, arg: impl AsRef<OsStr>) -> Self {
        self.cmd.arg(arg);
        self
    }

    /// Adds arguments.
    pub fn args<I, S>(mut self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        self.cmd.args(args);
        self
    }

    /// Sets an environment variable (also one of [`SCRUBBED_ENV`]).
    pub fn env(mut self, key: impl AsRef<OsStr>, value: impl AsRef<OsStr>) -> Self {
        self.cmd.env(key, value);
        self
    }

    /// Sets environment variables.
    pub fn envs<I, K, V>(mut self, vars: I) -> Self
    where
        I: IntoIterator<Item = (K, V)>,
        K: AsRef<OsStr>,
        V: AsRef<OsStr>,
    {
        self.cmd.envs(vars);
        self
    }

    /// Removes an inherited environment variable.
    pub fn env_remove(mut self, key: impl AsRef<OsStr>) -> Self {
        self.cmd.env_remove(key);
        self
    }

    /// Runs the child in `dir`.
    pub fn current_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.cmd.current_dir(dir);
        self
    }

    /// Gives the child a pipe as stdin (held by [`TestProcess::stdin`]; closed on drop):
    /// for a helper that blocks reading it until it is killed.
    pub fn stdin_piped(mut self) -> Self {
        self.stdin_piped = true;
        self
    }

    /// Where stdout goes (default [`Output::Buffer`]).
    pub fn stdout(mut self, out: Output) -> Self {
        self.stdout = out;
        self
    }

    /// Where stderr goes (default [`Output::Buffer`]).
    pub fn stderr(mut self, out: Output) -> Self {
        self.stderr = out;
        self
    }

    /// How long dropping the handle waits after SIGTERM before SIGKILL (default
    /// [`DEFAULT_STOP_GRACE`]; zero: SIGKILL at once).
    pub fn stop_grace(mut self, grace: Duration) -> Self {
        self.grace = grace;
        self
    }

    /// Starts the child; panics naming the executable if it cannot be started.
    #[track_caller]
    pub fn spawn(mut self) -> TestProcess {
        let (out_stdio, out_file) = stdio(&self.stdout, &self.name, "stdout");
        let (err_stdio, err_file) = stdio(&self.stderr, &self.name, "stderr");
        self.cmd.stdin(if self.stdin_piped { Stdio::piped() } else { Stdio::null() });
        self.cmd.stdout(out_stdio).stderr(err_stdio);
        let program = PathBuf::from(self.cmd.get_program());
        let mut child = match self.cmd.spawn() {
            Ok(c) => c,
            Err(e) => panic!("spawn {}: {e} (is it built? cargo build --bins)", program.display()),
        };
        let stdout = match child.stdout.take() {
            Some(pipe) => Captured::buffer(pipe),
            None => out_file.map_or(Captured::None, Captured::File),
        };
        let stderr = match child.stderr.take() {
            Some(pipe) => Captured::buffer(pipe),
            None => err_file.map_or(Captured::None, Captured::File),
        };
        let stdin = child.stdin.take();
        TestProcess { child, name: self.name, stdin, stdout, stderr, grace: self.grace }
    }

    /// Runs the child to its exit, at most `timeout` (then it is killed and the test
    /// panics, showing its stderr), and returns its status and output.
    #[track_caller]
    pub fn run(self, timeout: Duration) -> Finished {
        self.spawn().finish(timeout)
    }
}

fn stdio(out: &Output, name: &str, which: &str) -> (Stdio, Option<PathBuf>) {
    match out {
        Output::Null => (Stdio::null(), None),
        Output::Inherit => (Stdio::inherit(), None),
        Output::Buffer => (Stdio::piped(), None),
        Output::File(path) => {
            let file = File::create(path).or_panic(&format!("create {name}'s {which} file {}", path.display()));
            (Stdio::from(file), Some(path.clone()))
        }
    }
}

/// One captured output stream.
#[derive(Debug)]
enum Captured {
    None,
    File(PathBuf),
    Buffer(Arc<Mutex<Vec<u8>>>, Option<JoinHandle<()>>),
}

impl Captured {
    fn buffer(mut pipe: impl Read + Send + 'static) -> Self {
        let buf = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&buf);
        let reader = std::thread::spawn(move || {
            let mut chunk = [0u8; 4096];
            while let Ok(n @ 1..) = pipe.read(&mut chunk) {
                if let Ok(mut b) = sink.lock() {
                    b.extend_from_slice(&chunk[..n]);
                }
            }
        });
        Self::Buffer(buf, Some(reader))
    }

    /// After the exit: lets the reader take the last bytes (bounded, since a grandchild
    /// may still hold the pipe open).
    fn finish(&mut self) {
        if let Self::Buffer(_, reader) = self
            && let Some(r) = reader.take()
        {
            if try_wait_until(Duration::from_secs(2), Duration::from_millis(1), || r.is_finished()).is_some() {
                // A reader that panicked has lost nothing the buffer does not hold.
                drop(r.join());
            } else {
                *reader = Some(r);
            }
        }
    }

    fn text(&self) -> String {
        match self {
            Self::None => String::new(),
            Self::File(path) => {
                std::fs::read(path).map(|b| String::from_utf8_lossy(&b).into_owned()).unwrap_or_default()
            }
            Self::Buffer(buf, _) => buf.lock().map(|b| String::from_utf8_lossy(&b).into_owned()).unwrap_or_default(),
        }
    }
}

/// A running (or exited) child; stopped by SIGTERM, then SIGKILL, when dropped.
#[derive(Debug)]
pub struct TestProcess {
    child: Child,
    name: String,
    stdin: Option<ChildStdin>,
    stdout: Captured,
    stderr: Captured,
    grace: Duration,
}

impl TestProcess {
    /// The executable's file name, for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The child's pid.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The write end of its stdin, if [`Spawn::stdin_piped`].
    pub fn stdin(&mut self) -> Option<&mut ChildStdin> {
        self.stdin.as_mut()
    }

    /// Everything it wrote to stdout so far (empty for [`Output::Null`]/[`Output::Inherit`]).
    pub fn stdout_text(&self) -> String {
        self.stdout.text()
    }

    /// Everything it wrote to stderr so far (its log, for a failure message).
    pub fn stderr_text(&self) -> String {
        self.stderr.text()
    }

    /// Its exit status, `None` while it runs (never blocks).
    pub fn status(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Whether it is still running.
    pub fn is_running(&mut self) -> bool {
        self.status().is_none()
    }

    /// Sends `signal` (a signal number, e.g. `libc::SIGINT`) if it is still running (never
    /// to a reaped pid, which the OS may have reused).
    ///
    /// # Panics
    /// `signal` is not a named signal.
    #[track_caller]
    pub fn signal(&mut self, signal: i32) {
        self.send(Signal::from_named_raw(signal).or_panic(&format!("{signal} is not a signal")));
    }

    fn send(&mut self, signal: Signal) {
        if self.is_running() {
            // Fails only for a child that exited since the check: nothing to signal then.
            kill_process(Pid::from_child(&self.child), signal).unwrap_or(());
        }
    }

    /// SIGTERM: the clean shutdown every lightseek process handles.
    pub fn terminate(&mut self) {
        self.send(Signal::TERM);
    }

    /// SIGKILL, then reaps it.
    pub fn kill(&mut self) {
        self.send(Signal::KILL);
        drop(self.child.wait());
    }

    /// Waits at most `timeout` for the exit; `None` if it still runs then.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let deadline = Deadline::after(timeout);
        loop {
            if let Some(status) = self.status() {
                return Some(status);
            }
            if deadline.passed() {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5).min(deadline.remaining()));
        }
    }

    /// Waits at most `timeout` for the exit (then kills it and panics, showing its stderr)
    /// and returns its status and all of its output.
    #[track_caller]
    pub fn finish(mut self, timeout: Duration) -> Finished {
        let Some(status) = self.wait_timeout(timeout) else {
            self.kill();
            panic!("{} still running after {timeout:?}; stderr:\n{}", self.name, self.stderr_text());
        };
        self.stdout.finish();
        self.stderr.finish();
        Finished { status, stdout: self.stdout_text(), stderr: self.stderr_text() }
    }

    /// SIGTERM and the exit status within `timeout`; `None` if it had to be killed.
    pub fn stop(&mut self, timeout: Duration) -> Option<ExitStatus> {
        self.terminate();
        let status = self.wait_timeout(timeout);
        if status.is_none() {
            self.kill();
        }
        status
    }
}

impl Drop for TestProcess {
    fn drop(&mut self) {
        self.stdin = None;
        if self.is_running() {
            let grace = self.grace;
            if grace.is_zero() {
                self.kill();
            } else {
                self.stop(grace);
            }
        }
    }
}

/// What a process run to completion left: see [`Spawn::run`].
#[derive(Debug, Clone)]
pub struct Finished {
    /// How it ended.
    pub status: ExitStatus,
    /// Its stdout (empty unless buffered or written to a file).
    pub stdout: String,
    /// Its stderr (empty unless buffered or written to a file).
    pub stderr: String,
}

impl Finished {
    /// The exit code, `None` if a signal ended it.
    pub fn code(&self) -> Option<i32> {
        self.status.code()
    }

    /// stdout then stderr, for asserting on a message wherever it went.
    pub fn all_output(&self) -> String {
        format!("{}{}", self.stdout, self.stderr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustix::process::test_kill_process;

    fn sh(script: &str) -> Spawn {
        Spawn::path("/bin/sh").args(["-c", script])
    }

    #[test]
    fn run_captures_output_and_code() {
        let done = sh("echo out; echo err >&2; exit 3").run(Duration::from_secs(10));
        assert_eq!((done.code(), done.stdout.as_str(), done.stderr.as_str()), (Some(3), "out\n", "err\n"));
        assert_eq!(done.all_output(), "out\nerr\n");
    }

    #[test]
    fn env_and_args_reach_the_child_and_the_scrubbed_vars_do_not() {
        // SAFETY: no other thread of this test binary reads or writes RUST_LOG.
        unsafe { std::env::set_var("RUST_LOG", "trace") };
        let done =
            sh("echo \"$A $1 [${RUST_LOG-unset}]\"").arg("x").arg("first").env("A", "a").run(Duration::from_secs(10));
        assert_eq!(done.stdout, "a first [unset]\n");
    }

    #[test]
    fn output_to_a_file_is_read_back() {
        let dir = crate::ok(tempfile::tempdir());
        let log = dir.path().join("log");
        let mut p = sh("echo logged >&2; sleep 30").stderr(Output::File(log.clone())).spawn();
        crate::wait_until("the log line", Duration::from_secs(10), crate::POLL, || p.stderr_text() == "logged\n");
        assert!(p.is_running());
        assert_eq!(crate::ok(std::fs::read_to_string(&log)), "logged\n");
    }

    #[test]
    fn terminate_and_wait_give_the_signal_status() {
        use std::os::unix::process::ExitStatusExt;
        let mut p = sh("exec sleep 30").spawn();
        assert!(p.is_running());
        assert_eq!(p.wait_timeout(Duration::from_millis(20)), None);
        p.terminate();
        let status = p.wait_timeout(Duration::from_secs(10));
        assert_eq!(status.and_then(|s| s.signal()), Some(Signal::TERM.as_raw()));
        assert_eq!(p.status(), status, "the status stays known after the exit");
    }

    #[test]
    fn drop_stops_a_running_child() {
        let p = sh("exec sleep 30").spawn();
        let pid = Pid::from_raw(i32::try_from(p.pid()).unwrap()).unwrap();
        drop(p);
        let alive = test_kill_process(pid).is_ok();
        assert!(!alive, "pid {pid} survived the drop");
    }

    #[test]
    fn drop_kills_a_child_that_ignores_sigterm() {
        let start = std::time::Instant::now();
        let p =
            sh("trap '' TERM; echo ready; while :; do sleep 0.05; done").stop_grace(Duration::from_millis(200)).spawn();
        crate::wait_until("the trap to be set", Duration::from_secs(10), crate::POLL, || p.stdout_text() == "ready\n");
        drop(p);
        assert!(start.elapsed() < Duration::from_secs(5));
    }

    #[test]
    fn a_piped_stdin_holds_a_reader_until_dropped() {
        let mut p = sh("read line; echo got:$line").stdin_piped().spawn();
        assert_eq!(p.wait_timeout(Duration::from_millis(100)), None, "it waits for its stdin");
        if let Some(stdin) = p.stdin() {
            crate::ok(std::io::Write::write_all(stdin, b"hi\n"));
        }
        assert!(p.wait_timeout(Duration::from_secs(10)).is_some_and(|s| s.success()));
        crate::wait_until("its answer", Duration::from_secs(10), crate::POLL, || p.stdout_text() == "got:hi\n");
    }

    #[test]
    fn finish_gives_the_output_of_a_process_started_earlier() {
        let p = sh("sleep 0.05; echo done").spawn();
        let pid = p.pid();
        let done = p.finish(Duration::from_secs(10));
        assert!(pid > 0 && done.status.success());
        assert_eq!(done.stdout, "done\n");
    }

    #[test]
    #[should_panic(expected = "still running after")]
    fn run_panics_on_a_hang() {
        drop(sh("exec sleep 30").run(Duration::from_millis(50)));
    }

    #[test]
    fn bin_path_is_in_the_target_dir() {
        let p = bin_path("no-such-binary");
        assert_eq!(p.parent(), Some(bin_dir().as_path()));
        assert!(bin_dir().join("deps").is_dir(), "{}", bin_dir().display());
    }
}
