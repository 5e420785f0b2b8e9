//! The loopback missions on the deterministic harness: the whole stack (tb3-sim's world,
//! sensor-driver, lightseekd, motor-bridge, each its own loop) in virtual time, judged from
//! what its bus carried. What the real-time suite ran for 75-88 s of wall time a mission
//! takes well under a second here, and each result is checked over several seeds.
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

mod judge;
mod missions;
mod modes;
mod motor_faults;
mod restarts;
mod safety_chain;
mod sensor_faults;
