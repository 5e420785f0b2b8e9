//! Inter-process behaviour of the bus, exercised in one process with two iceoryx2 nodes.
//! Every test uses its own prefix (`ServiceNames::unique`), so tests run in parallel.

mod modes;
mod node;
mod open;
mod port;
