//! `tb3-sim`: one simulated TurtleBot3 world behind fake devices on pseudo-terminals, for
//! the no-hardware demo and the end-to-end tests. The real `sensor-driver` and
//! `motor-bridge` open the ptys as if they were the serial ports. Modules without a link are
//! private: only the binary uses them.
//!
//! - [`config`]: CLI flags and TOML file;
//! - [`faults`]: the `--faults` SPEC and its schedule;
//! - [`link`], `ports`: the serial links, the sensor board and the rest of the loop's I/O, as traits;
//! - [`pty`], [`outbox`]: pseudo-terminals behind symlinks, non-blocking writes;
//! - `light_port`: the `$LUX` light sensor (emulated by `lightseek-emu`) on its pty;
//! - [`firmware_board`]: or the shipped sketch on an emulated Uno (`--sensor firmware-*`);
//! - `motor`: the Dynamixel motor device (emulated by `lightseek-emu`) on its pty;
//! - [`scenario`]: the world a preset describes;
//! - [`truth`], `health`: ground truth CSV and Health record;
//! - [`timing`]: when lines went in and wheel commands came out, for `lightseek bench`;
//! - [`node`]: the 1 kHz loop tying it together, sans-IO (time handed in, I/O through `ports`);
//! - `world_loop`: its real host on ptys, iceoryx2 and CLOCK_MONOTONIC;
//! - [`process`]: the runtime's process skeleton around the loop.

pub mod config;
pub mod faults;
pub mod firmware_board;
mod health;
mod light_port;
pub mod link;
mod log_writer;
mod motor;
pub mod node;
pub mod outbox;
mod ports;
pub mod process;
pub mod pty;
pub mod scenario;
pub mod timing;
pub mod truth;
mod world_loop;
