//! The emulated sensor board: a shipped sketch's ELF running on `avr-board`
//! (firmware/sim/avr-board.c, libsimavr) as a child process. The world's light at the
//! sensor point goes to its stdin (`lux <value>`), its UART bytes come back on its stdout,
//! and the board's faults (sensor not answering, reset, power) are commands too.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use rustix::fs::{OFlags, fcntl_getfl, fcntl_setfl};

/// Which sketch runs on the emulated board.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sketch {
    /// `firmware/bh1750`: a BH1750 on I2C (values in lux).
    Bh1750,
    /// `firmware/photodiode`: a photodiode on A0 (values in ADC counts).
    Photodiode,
}

impl Sketch {
    /// The sketch's directory and file name under firmware/.
    pub fn name(self) -> &'static str {
        match self {
            Sketch::Bh1750 => "bh1750",
            Sketch::Photodiode => "photodiode",
        }
    }
}

/// The photodiode's voltage per lux at A0 [mV/lx]: 1000 lx (the tb3 lamp's peak) gives
/// 4 V, ADC count 819 of 1023.
pub const PHOTODIODE_MV_PER_LUX: f64 = 4.0;

/// The sensor's noise, as the preset's `world.sensor` gives it: standard deviation
/// `hypot(rel x lux, abs_lx)`, fresh per conversion (the world's own model is per sample).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SensorNoise {
    /// Relative part (0.01 = 1 %).
    pub rel: f64,
    /// Floor [lx].
    pub abs_lx: f64,
    /// Seed of the harness's noise stream.
    pub seed: u64,
}

/// Where the harness and the ELF are.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardFiles {
    /// The `avr-board` binary.
    pub harness: PathBuf,
    /// The sketch's ELF.
    pub elf: PathBuf,
}

impl BoardFiles {
    /// `DIR/avr-board` and `DIR/<sketch>/<sketch>.elf` (scripts/build-firmware.sh's layout),
    /// or `elf` when given (a test build).
    pub fn in_dir(dir: &Path, sketch: Sketch, elf: Option<&Path>) -> Self {
        let name = sketch.name();
        Self {
            harness: dir.join("avr-board"),
            elf: elf.map_or_else(|| dir.join(name).join(format!("{name}.elf")), Path::to_owned),
        }
    }

    /// The build script's output next to the running binary: `target/firmware` for
    /// `target/{debug,release}/tb3-sim`.
    pub fn default_dir() -> PathBuf {
        std::env::current_exe()
            .ok()
            .and_then(|exe| exe.parent().and_then(Path::parent).map(|t| t.join("firmware")))
            .unwrap_or_else(|| PathBuf::from("target/firmware"))
    }
}

/// Why the board could not start or went away.
#[derive(Debug, thiserror::Error)]
pub enum BoardError {
    /// A file is missing: the firmware is not built.
    #[error("{path} not found: run scripts/build-firmware.sh (needs gcc-avr, arduino-core-avr, libsimavr-dev)")]
    Missing {
        /// The missing file.
        path: PathBuf,
    },
    /// The harness could not be started.
    #[error("cannot start {path}: {source}")]
    Spawn {
        /// The harness.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// Talking to the harness failed (it died).
    #[error("emulated board: {0}")]
    Io(#[from] std::io::Error),
}

/// The running harness.
#[derive(Debug)]
pub struct FirmwareBoard {
    child: Child,
    stdin: ChildStdin,
    stdout: ChildStdout,
    last_lux: f64,
    command: String,
}

impl FirmwareBoard {
    /// Starts the board (it boots at once) seeing `lux`, its sensor with the world's noise
    /// (`noise_rel`, `noise_abs` [lx], seeded).
    pub fn spawn(files: &BoardFiles, lux: f64, noise: SensorNoise) -> Result<Self, BoardError> {
        for path in [&files.harness, &files.elf] {
            if !path.exists() {
                return Err(BoardError::Missing { path: path.clone() });
            }
        }
        let spawn_err = |source| BoardError::Spawn { path: files.harness.clone(), source };
        let mut child = Command::new(&files.harness)
            .arg("--elf")
            .arg(&files.elf)
            .arg("--uart-stdout")
            .arg("--lux")
            .arg(format!("{lux}"))
            .arg("--mv-per-lux")
            .arg(format!("{PHOTODIODE_MV_PER_LUX}"))
            .arg("--noise-rel")
            .arg(format!("{}", noise.rel))
            .arg("--noise-abs")
            .arg(format!("{}", noise.abs_lx))
            .arg("--seed")
            .arg(format!("{}", noise.seed))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(spawn_err)?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            // Both were requested as pipes; without them the board is useless.
            kill(&mut child);
            return Err(spawn_err(std::io::Error::other("no pipes to the harness")));
        };
        let flags = fcntl_getfl(&stdout).map_err(std::io::Error::from)?;
        fcntl_setfl(&stdout, flags | OFlags::NONBLOCK).map_err(std::io::Error::from)?;
        Ok(Self { child, stdin, stdout, last_lux: lux, command: String::with_capacity(64) })
    }

    fn send(&mut self, line: std::fmt::Arguments<'_>) -> Result<(), BoardError> {
        use std::fmt::Write as _;
        self.command.clear();
        // Writing into a String cannot fail.
        if self.command.write_fmt(line).is_ok() {
            self.command.push('\n');
        }
        self.stdin.write_all(self.command.as_bytes())?;
        Ok(())
    }

    /// The light at the sensor now [lx]; sent only when it changed.
    pub fn set_light(&mut self, lux: f64) -> Result<(), BoardError> {
        if lux == self.last_lux || !lux.is_finite() {
            return Ok(());
        }
        self.last_lux = lux;
        self.send(format_args!("lux {lux:.4}"))
    }

    /// The reset button.
    pub fn reset(&mut self) -> Result<(), BoardError> {
        self.send(format_args!("reset"))
    }

    /// Board power (USB plugged or not); power on boots it.
    pub fn power(&mut self, on: bool) -> Result<(), BoardError> {
        self.send(format_args!("power {}", u8::from(on)))
    }

    /// The sensor stops answering on its bus (true) or is back (false).
    pub fn sensor_silent(&mut self, silent: bool) -> Result<(), BoardError> {
        self.send(format_args!("nack {}", u8::from(silent)))
    }

    /// The sensor stuck, its value held (true), or working again (false).
    pub fn freeze(&mut self, frozen: bool) -> Result<(), BoardError> {
        self.send(format_args!("freeze {}", u8::from(frozen)))
    }

    /// UART bytes the board sent since the last call; 0 when none.
    pub fn read_uart(&mut self, buf: &mut [u8]) -> Result<usize, BoardError> {
        match self.stdout.read(buf) {
            Ok(0) => Err(BoardError::Io(std::io::Error::new(std::io::ErrorKind::UnexpectedEof, "the harness exited"))),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock || e.kind() == std::io::ErrorKind::Interrupted => {
                Ok(0)
            }
            Err(e) => Err(e.into()),
        }
    }
}

fn kill(child: &mut Child) {
    // Already gone is fine; the wait reaps it either way.
    if let Err(e) = child.kill() {
        tracing::debug!("emulated board already exited: {e}");
    }
    if let Err(e) = child.wait() {
        tracing::debug!("cannot reap the emulated board: {e}");
    }
}

impl Drop for FirmwareBoard {
    fn drop(&mut self) {
        kill(&mut self.child);
    }
}
