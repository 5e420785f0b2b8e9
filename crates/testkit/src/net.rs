//! A TCP port for a test's server: one the kernel had free a moment ago on localhost.

use std::net::TcpListener;

use crate::or_panic::OrPanic;

/// A localhost TCP port that was free when asked (the kernel's pick for port 0). Another
/// process may take it before the test binds it: good enough for tests on one machine.
pub fn free_tcp_port() -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").or_panic("bind 127.0.0.1:0");
    listener.local_addr().or_panic("the bound address").port()
}
