//! Unit tests of the library modules, one file per source module; no serial port, no bus.

mod bus;
mod config;
mod driver;
mod health;
mod link;
mod node;
mod stream;

#[global_allocator]
static GLOBAL: lightseek_testkit::CountingAlloc = lightseek_testkit::CountingAlloc;
