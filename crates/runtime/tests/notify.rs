//! The skeleton's sd_notify sequence, against a fake systemd socket. One test in this binary:
//! it sets `NOTIFY_SOCKET` for the whole process.

use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::time::Duration;

use lightseek_runtime::{ConfigError, Exit, Process, Reported, Shutdown, Systemd, run};

#[derive(Debug, clap::Parser)]
#[command(name = "notifier")]
struct Cli {
    /// ready, ready-stop (sends STOPPING itself), or fail (before READY).
    #[arg(long)]
    mode: String,
}

#[derive(Default, serde::Deserialize)]
struct Config {}

impl lightseek_runtime::config::CommonSection for Config {
    fn skeleton_rt(&self) -> Option<lightseek_runtime::rt::RtSettings> {
        None
    }
}

struct Notifier;

impl Process for Notifier {
    type Cli = Cli;
    type Config = Config;
    type Valid = String;
    type Error = Reported;

    fn config_path(_cli: &Cli) -> Option<&Path> {
        None
    }
    fn apply_cli(_config: &mut Config, _cli: &Cli) {}
    fn validate(_config: Config, cli: &Cli) -> Result<String, ConfigError> {
        Ok(cli.mode.clone())
    }
    fn log_level(_valid: &String) -> &str {
        "info"
    }
    fn run(mode: String, _shutdown: &Shutdown, systemd: &mut Systemd) -> Result<(), Reported> {
        match mode.as_str() {
            "ready" => {
                systemd.ready();
                systemd.keep_alive();
                Ok(())
            }
            "ready-stop" => {
                systemd.ready();
                systemd.stopping();
                Ok(())
            }
            _ => Exit::Device.into_result(),
        }
    }
}

fn received(socket: &UnixDatagram) -> Vec<String> {
    let mut out = Vec::new();
    let mut buf = [0u8; 256];
    while let Ok(n) = socket.recv(&mut buf) {
        out.push(String::from_utf8_lossy(&buf[..n]).trim().to_owned());
    }
    out
}

#[test]
fn ready_then_stopping_once_and_nothing_before_ready() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notify.sock");
    let socket = UnixDatagram::bind(&path).unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(100))).unwrap();
    // SAFETY: the only test in this binary; no other thread reads the environment yet.
    unsafe { std::env::set_var("NOTIFY_SOCKET", &path) };
    let cli = |mode: &str| <Cli as clap::Parser>::parse_from(["notifier", "--mode", mode]);

    assert_eq!(run::<Notifier>(cli("ready")), Exit::Ok);
    assert_eq!(received(&socket), ["READY=1", "STOPPING=1"]);

    assert_eq!(run::<Notifier>(cli("ready-stop")), Exit::Ok);
    assert_eq!(received(&socket), ["READY=1", "STOPPING=1"]);

    assert_eq!(run::<Notifier>(cli("fail")), Exit::Device);
    assert!(received(&socket).is_empty());
}
